# Runs a program and succeeds only if it exits with the expected status and its output (stdout
# and stderr together) matches a regular expression.
# Usage: cmake -DEXE=... "-DARGS=a;b;c" -DEXPECT_STATUS=N -DEXPECT_OUTPUT=regex -P expect_exit.cmake
execute_process(COMMAND "${EXE}" ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT rc STREQUAL "${EXPECT_STATUS}")
  message(FATAL_ERROR "${EXE} ${ARGS}: exit status ${rc}, expected ${EXPECT_STATUS}\n${out}${err}")
endif()
if(NOT "${out}${err}" MATCHES "${EXPECT_OUTPUT}")
  message(FATAL_ERROR "${EXE} ${ARGS}: output does not match '${EXPECT_OUTPUT}':\n${out}${err}")
endif()
message(STATUS "exit status ${rc} as expected")
