# Host programs: the model demo (the main job until the closed loop exists), the KDL reference
# chain (an independent oracle for tests and benchmarks) and the benchmark executable.
add_executable(model_demo model_demo.cpp)
target_link_libraries(model_demo PRIVATE planner)
softmpc_target(model_demo)

# Identification of the pad from contact data (issue 7): the fits, pure functions of samples.
add_library(sysid_fit STATIC sysid/fit.cpp sysid/log_samples.cpp)
target_link_libraries(sysid_fit PUBLIC planner)
target_include_directories(sysid_fit PUBLIC ${PROJECT_SOURCE_DIR})
softmpc_target(sysid_fit)
add_executable(sysid sysid/main.cpp)
target_link_libraries(sysid PRIVATE sysid_fit firmware_setup firmware_setup_json)
softmpc_target(sysid)
install(TARGETS sysid RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Wake-up latency of our RT thread + periodic loop, side by side with cyclictest (issue 4).
add_executable(rt_jitter rt_jitter/main.cpp rt_jitter/cyclictest.cpp rt_jitter/load.cpp)
target_link_libraries(rt_jitter PRIVATE rt config firmware_setup firmware_setup_json)
target_include_directories(rt_jitter PRIVATE ${PROJECT_SOURCE_DIR})
softmpc_target(rt_jitter)
install(TARGETS rt_jitter RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(SOFTMPC_BUILD_TESTS OR SOFTMPC_BUILD_BENCH)
  include(${CMAKE_CURRENT_SOURCE_DIR}/kuka_sim_link.cmake)
  add_library(kdl_reference STATIC reference/kdl_chain.cpp)
  target_link_libraries(kdl_reference PUBLIC config softmpc_kdl)
  softmpc_target(kdl_reference)

  # The direct-collocation NLP of Formulation 1 solved by Ipopt (offline baseline, allocates).
  add_library(ipopt_baseline STATIC baselines/ipopt_collocation.cpp)
  target_link_libraries(ipopt_baseline PUBLIC planner softmpc_ipopt)
  softmpc_target(ipopt_baseline)

  # The paper's solver comparison (all six methods) and the MPC solve times.
  # Horizon problems from a closed-loop log, solved by every solver (to_benchmark --problems).
  add_library(horizon_problems STATIC to_benchmark/horizon_problems.cpp)
  target_link_libraries(horizon_problems PUBLIC planner ipopt_baseline)
  softmpc_target(horizon_problems)
  add_executable(to_benchmark to_benchmark/main.cpp)
  target_link_libraries(to_benchmark PRIVATE planner ipopt_baseline horizon_problems
                                             firmware_setup firmware_setup_json)
  target_compile_definitions(to_benchmark PRIVATE SOFTMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  softmpc_target(to_benchmark)

  # The KUKA simulator (MuJoCo plant; the FRI/RDT servers join it).
  add_subdirectory(kuka_sim)

  # The main job: kuka_sim (real time) and the firmware executable as two processes on
  # loopback, then the run scored on the ground truth by tools/scripts/score_run.py.
  add_executable(demo demo/main.cpp)
  target_link_libraries(demo PRIVATE firmware_app)
  target_compile_definitions(demo PRIVATE SOFTMPC_KUKA_SIM_EXE="$<TARGET_FILE:kuka_sim>"
                                          SOFTMPC_FIRMWARE_EXE="$<TARGET_FILE:firmware_main>"
                                          SOFTMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(demo kuka_sim firmware_main)
  softmpc_target(demo)
  # Installed as bin/demo with the scorer in share/softmpc/scripts: installed, the demo finds
  # firmware, kuka_sim, the model and the scorer beside itself; in the build tree, through the
  # compile definitions above.
  install(TARGETS demo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(PROGRAMS scripts/score_run.py experiments/grid.py
          DESTINATION ${CMAKE_INSTALL_DATADIR}/softmpc/scripts)
endif()

if(SOFTMPC_BUILD_BENCH)
  add_executable(bench bench/main.cpp bench/model_bench.cpp bench/kdl_bench.cpp
                       bench/solver_bench.cpp bench/admm_bench.cpp bench/rti_bench.cpp bench/rt_bench.cpp
                       bench/handoff_bench.cpp
                       bench/link_bench.cpp bench/sim_bench.cpp)
  target_link_libraries(bench PRIVATE planner kdl_reference benchmark::benchmark Boost::headers
                                      firmware_link firmware_control kuka_sim_cell)
  softmpc_target(bench)
endif()

# libFuzzer targets of the link decoders (clang only): see tools/fuzz/README.md.
if(SOFTMPC_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
