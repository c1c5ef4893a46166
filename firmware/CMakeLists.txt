# The deployable controller (links, control law, supervisor, threads, main) composes planner and
# rt. So far it holds the robot and sensor links' codecs (firmware/link, issue 5).

# Wire codecs and client sessions of the KUKA FRI 1.x and ATI RDT links: no heap in the loop,
# no exceptions, no planner.
add_library(firmware_link STATIC link/fri_codec.cpp link/rdt_codec.cpp link/fri_session.cpp
                             link/rdt_client.cpp)
target_link_libraries(firmware_link PUBLIC rt config)
target_include_directories(firmware_link PUBLIC ${PROJECT_SOURCE_DIR})
softmpc_target(firmware_link)
if(SOFTMPC_BUILD_FUZZ)
  # Coverage feedback for libFuzzer inside the decoders, and their memory checked (tools/fuzz).
  target_compile_options(firmware_link PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
endif()

add_library(firmware INTERFACE)
target_link_libraries(firmware INTERFACE planner rt firmware_link)
