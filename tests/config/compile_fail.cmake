# Proves that an invalid value in a real configuration header fails to compile: copies config/
# into a scratch folder, replaces one exact piece of text (FROM -> TO, which must occur exactly
# once) in HEADER (e.g. config/task.hpp), compiles a TU that includes every configuration
# header (the product's config/config.hpp and all of config/tools/), and succeeds only if the
# compiler rejects it with a static_assert whose message contains EXPECT (literally).
# Usage: cmake -DSOURCE_DIR=... -DWORK_DIR=... -DCXX=... -DHEADER=... -DFROM=... -DTO=...
#        -DEXPECT=... -P compile_fail.cmake
file(REMOVE_RECURSE "${WORK_DIR}")
file(COPY "${SOURCE_DIR}/config" DESTINATION "${WORK_DIR}")
set(path "${WORK_DIR}/${HEADER}")
if(NOT EXISTS "${path}")
  message(FATAL_ERROR "no header ${HEADER} under ${SOURCE_DIR}")
endif()
file(READ "${path}" text)
string(FIND "${text}" "${FROM}" at)
string(FIND "${text}" "${FROM}" last REVERSE)
if(at EQUAL -1)
  message(FATAL_ERROR "mutation text not found in ${HEADER}: ${FROM}")
endif()
if(NOT at EQUAL last)
  message(FATAL_ERROR "mutation text occurs more than once in ${HEADER}: ${FROM}")
endif()
string(REPLACE "${FROM}" "${TO}" text "${text}")
file(WRITE "${path}" "${text}")
file(GLOB tool_headers RELATIVE "${WORK_DIR}" "${WORK_DIR}/config/tools/*.hpp")
set(tu "#include \"config/config.hpp\"\n")
foreach(header ${tool_headers})
  string(APPEND tu "#include \"${header}\"\n")
endforeach()
file(WRITE "${WORK_DIR}/tu.cpp" "${tu}int main() { return 0; }\n")
execute_process(COMMAND "${CXX}" -std=c++20 -fsyntax-only -I "${WORK_DIR}" "${WORK_DIR}/tu.cpp"
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
if(rc EQUAL 0)
  message(FATAL_ERROR "${HEADER} with '${TO}' compiled; it must not")
endif()
string(FIND "${err}" "static assertion failed" failed)
string(FIND "${err}" "${EXPECT}" expected)
if(failed EQUAL -1 OR expected EQUAL -1)
  message(FATAL_ERROR "rejected, but not by the expected static_assert '${EXPECT}':\n${err}")
endif()
message(STATUS "rejected as expected: ${EXPECT}")
