# Proves that an invalid value in the real configuration header fails to compile: copies
# config/ into a scratch folder, replaces one exact piece of text (FROM -> TO), compiles a TU
# that includes the header, and succeeds only if the compiler rejects it with a static_assert
# whose message matches EXPECT.
# Usage: cmake -DSOURCE_DIR=... -DWORK_DIR=... -DCXX=... -DFROM=... -DTO=... -DEXPECT=... -P
file(REMOVE_RECURSE "${WORK_DIR}")
file(COPY "${SOURCE_DIR}/config" DESTINATION "${WORK_DIR}")
file(READ "${WORK_DIR}/config/config.hpp" text)
string(FIND "${text}" "${FROM}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "mutation text not found in config.hpp: ${FROM}")
endif()
string(REPLACE "${FROM}" "${TO}" text "${text}")
file(WRITE "${WORK_DIR}/config/config.hpp" "${text}")
file(WRITE "${WORK_DIR}/tu.cpp" "#include \"config/config.hpp\"\nint main() { return 0; }\n")
execute_process(COMMAND "${CXX}" -std=c++20 -fsyntax-only -I "${WORK_DIR}" "${WORK_DIR}/tu.cpp"
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
if(rc EQUAL 0)
  message(FATAL_ERROR "config.hpp with '${TO}' compiled; it must not")
endif()
if(NOT err MATCHES "static assertion failed" OR NOT err MATCHES "${EXPECT}")
  message(FATAL_ERROR "rejected, but not by the expected static_assert '${EXPECT}':\n${err}")
endif()
message(STATUS "rejected as expected: ${EXPECT}")
