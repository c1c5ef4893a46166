# libFuzzer targets of the link decoders (clang only; see README.md). The decoders themselves
# are instrumented for coverage in firmware/CMakeLists.txt when SOFTMPC_BUILD_FUZZ is on.
foreach(decoder fri_monitoring fri_command rdt)
  add_executable(${decoder}_fuzz ${decoder}_fuzz.cpp)
  target_link_libraries(${decoder}_fuzz PRIVATE firmware_link)
  softmpc_target(${decoder}_fuzz)
  target_compile_options(${decoder}_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${decoder}_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
