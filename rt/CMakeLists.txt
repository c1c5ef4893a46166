# Real-time primitives, nothing robot-specific. (Issue 4 adds rings, buffers, threads, clocks.)
add_library(rt STATIC alloc_counter.cpp udp_socket.cpp rt_thread.cpp periodic_loop.cpp
                      idle_poller.cpp stop_signals.cpp)
target_include_directories(rt PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_features(rt PUBLIC cxx_std_20)
softmpc_target(rt)
