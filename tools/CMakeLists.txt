# Host programs: the model demo (the main job until the closed loop exists), the KDL reference
# chain (an independent oracle for tests and benchmarks) and the benchmark executable.
add_executable(model_demo model_demo.cpp)
target_link_libraries(model_demo PRIVATE planner)
softmpc_target(model_demo)

if(SOFTMPC_BUILD_TESTS OR SOFTMPC_BUILD_BENCH)
  add_library(kdl_reference STATIC reference/kdl_chain.cpp)
  target_link_libraries(kdl_reference PUBLIC config softmpc_kdl)
  softmpc_target(kdl_reference)
endif()

if(SOFTMPC_BUILD_BENCH)
  add_executable(bench bench/main.cpp bench/model_bench.cpp bench/kdl_bench.cpp
                       bench/solver_bench.cpp bench/admm_bench.cpp)
  target_link_libraries(bench PRIVATE planner kdl_reference benchmark::benchmark)
  softmpc_target(bench)
endif()
