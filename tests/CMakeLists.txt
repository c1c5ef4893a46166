include(GoogleTest)

# softmpc_test(<name> <sources...>): one gtest executable per test group, registered with ctest.
function(softmpc_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE planner rt GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  softmpc_target(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# softmpc_rt_test(<name> <sources...>): a test group of rt/ alone (no planner: rt knows no
# robot), labelled "threads": the tsan preset builds and runs only these.
function(softmpc_rt_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE rt Eigen3::Eigen GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  softmpc_target(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS threads)
endfunction()

softmpc_test(contact_tests
  planner/model/hertz_test.cpp
  planner/model/contact_model_test.cpp
)
softmpc_test(robot_tests
  planner/model/kinematics_test.cpp
  planner/model/dynamics_test.cpp
  planner/model/dynamics_derivatives_test.cpp
)
target_link_libraries(robot_tests PRIVATE kdl_reference)
softmpc_test(coupled_tests
  planner/model/coupled_dynamics_test.cpp
  planner/model/contact_constraint_test.cpp
  planner/model/continuous_linearization_test.cpp
)
softmpc_test(reference_tests planner/reference/reference_test.cpp
  planner/reference/periodic_spline_test.cpp)
softmpc_rt_test(rt_tests
  rt/alloc_counter_test.cpp
  rt/udp_socket_test.cpp
  rt/spsc_ring_test.cpp
  rt/latest_value_test.cpp
  rt/latency_histogram_test.cpp
  rt/periodic_loop_test.cpp
  rt/rt_thread_test.cpp
  rt/idle_poller_test.cpp
)

softmpc_test(ocp_tests
  planner/ocp/cost_test.cpp
  planner/ocp/projection_test.cpp
  planner/ocp/arm_problem_test.cpp
  planner/ocp/knot_projection_test.cpp
  planner/ocp/arm_admm_test.cpp
  planner/ocp/penalty_problem_test.cpp
)
softmpc_test(solver_tests
  planner/solver/ilqr_test.cpp
  planner/solver/differential_ik_test.cpp
  planner/solver/admm_convex_test.cpp
)
softmpc_test(mpc_tests planner/mpc/mpc_planner_test.cpp planner/mpc/arrival_delay_test.cpp
             planner/mpc/rti_planner_test.cpp)
softmpc_test(motion_tests firmware/motion/linear_motion_test.cpp)
target_link_libraries(motion_tests PRIVATE firmware_motion kdl_reference)
target_link_libraries(mpc_tests PRIVATE kdl_reference)
softmpc_test(baseline_tests
  tools/ipopt_collocation_test.cpp
)
target_link_libraries(baseline_tests PRIVATE ipopt_baseline)
softmpc_test(horizon_problem_tests tools/horizon_problems_test.cpp)
target_link_libraries(horizon_problem_tests PRIVATE horizon_problems)
# The long optimality checks (label long: ctest --preset long; excluded from the others).
add_executable(optimality_long_tests tools/optimality_long_test.cpp)
target_link_libraries(optimality_long_tests PRIVATE horizon_problems planner GTest::gtest
                                                    GTest::gtest_main)
target_include_directories(optimality_long_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(
  optimality_long_tests
  PRIVATE SOFTMPC_HORIZON_SAMPLES="${CMAKE_CURRENT_SOURCE_DIR}/tools/data/horizon_samples_circle.csv")
softmpc_target(optimality_long_tests)
gtest_discover_tests(optimality_long_tests DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS long TIMEOUT 1800)
softmpc_test(config_tests
  config/config_checks_test.cpp
  config/time_test.cpp
)

# Link codecs (issue 5). libprotobuf, from a test-only .proto, is the oracle of the FRI codec;
# its generated code is a library of its own, without our warnings, included as SYSTEM.
protobuf_generate_cpp(FRI_TEST_PROTO_SRCS FRI_TEST_PROTO_HDRS firmware/link/fri_test.proto)
add_library(fri_test_proto STATIC ${FRI_TEST_PROTO_SRCS})
target_include_directories(fri_test_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(fri_test_proto PUBLIC protobuf::libprotobuf)
add_library(fri_oracle STATIC firmware/link/fri_oracle.cpp)
target_link_libraries(fri_oracle PUBLIC fri_test_proto firmware_link)
softmpc_target(fri_oracle)
add_executable(link_tests
  firmware/link/protobuf_wire_test.cpp
  firmware/link/fri_codec_oracle_test.cpp
  firmware/link/fri_codec_malformed_test.cpp
  firmware/link/rdt_codec_test.cpp
  firmware/link/fri_session_test.cpp
  firmware/link/rdt_client_test.cpp
  firmware/link/answer_timing_test.cpp
)
target_link_libraries(link_tests PRIVATE firmware_link fri_oracle GTest::gtest GTest::gtest_main)
softmpc_target(link_tests)
gtest_discover_tests(link_tests DISCOVERY_TIMEOUT 60)
# The fuzz targets' entry points (tools/fuzz) replayed over the checked-in corpus with GCC; the
# corpus generator (valid messages from the oracle, truncations, flips) is built on demand.
foreach(decoder fri_monitoring fri_command rdt)
  add_executable(${decoder}_replay ${PROJECT_SOURCE_DIR}/tools/fuzz/${decoder}_fuzz.cpp
                                   ${PROJECT_SOURCE_DIR}/tools/fuzz/replay_main.cpp)
  target_link_libraries(${decoder}_replay PRIVATE firmware_link)
  softmpc_target(${decoder}_replay)
  add_dependencies(link_tests ${decoder}_replay)
  add_test(NAME FuzzCorpus.${decoder}
           COMMAND ${decoder}_replay ${CMAKE_CURRENT_SOURCE_DIR}/firmware/link/corpus/${decoder})
endforeach()
add_executable(link_corpus_gen EXCLUDE_FROM_ALL firmware/link/make_corpus.cpp)
target_link_libraries(link_corpus_gen PRIVATE fri_oracle)
softmpc_target(link_corpus_gen)

# The pad's identification fits (tools/sysid/fit) on synthetic data with known parameters.
softmpc_test(sysid_tests tools/sysid_fit_test.cpp tools/sysid_log_samples_test.cpp)
target_link_libraries(sysid_tests PRIVATE sysid_fit)

# The simulator's link sides (tools/kuka_sim) against the firmware's clients (issue 5).
add_executable(sim_link_tests tools/kuka_sim_link_test.cpp)
target_link_libraries(sim_link_tests PRIVATE kuka_sim_link firmware_link GTest::gtest
                                             GTest::gtest_main)
softmpc_target(sim_link_tests)
gtest_discover_tests(sim_link_tests DISCOVERY_TIMEOUT 60)

# Mutations of the real configuration headers that must fail to compile (one per check).
include(config/mutations.cmake)

# The simulator's MuJoCo plant (tools/kuka_sim/plant.*) against closed forms (issue 5).
add_executable(sim_tests tools/kuka_sim_plant_test.cpp tools/kuka_sim_mujoco_contact_test.cpp
                         tools/kuka_sim_mismatch_test.cpp)
target_link_libraries(sim_tests PRIVATE kuka_sim_plant rt GTest::gtest GTest::gtest_main)
target_include_directories(sim_tests PRIVATE ${PROJECT_SOURCE_DIR})
softmpc_target(sim_tests)
gtest_discover_tests(sim_tests DISCOVERY_TIMEOUT 60)

# The simulated cell end to end: firmware clients against the simulator in a thread and the
# kuka_sim executable in a process (issue 5).
add_executable(sim_cell_tests tools/kuka_sim_cell_test.cpp tools/kuka_sim_random_start_test.cpp
                              tools/kuka_sim_mismatch_cell_test.cpp)
target_link_libraries(sim_cell_tests PRIVATE kuka_sim_cell firmware_link planner GTest::gtest
                                             GTest::gtest_main)
target_compile_definitions(sim_cell_tests PRIVATE SOFTMPC_KUKA_SIM_EXE="$<TARGET_FILE:kuka_sim>")
add_dependencies(sim_cell_tests kuka_sim)
softmpc_target(sim_cell_tests)
gtest_discover_tests(sim_cell_tests DISCOVERY_TIMEOUT 60)

# The firmware's safety supervisor (a pure state machine) against its transition table.
add_executable(supervisor_tests firmware/supervisor/supervisor_test.cpp)
target_link_libraries(supervisor_tests PRIVATE firmware_supervisor rt GTest::gtest
                                               GTest::gtest_main)
target_include_directories(supervisor_tests PRIVATE ${PROJECT_SOURCE_DIR})
softmpc_target(supervisor_tests)
gtest_discover_tests(supervisor_tests DISCOVERY_TIMEOUT 60)

# The firmware's control loop units (issue 6): plan sampling, estimators and the control law,
# against closed forms and the KDL chain.
softmpc_test(control_tests
  firmware/control/plan_test.cpp
  firmware/control/estimator_test.cpp
  firmware/control/control_law_test.cpp
  firmware/control/low_pass_test.cpp
  firmware/control/command_limiter_test.cpp
  firmware/control/surface_tracker_test.cpp
  firmware/control/force_cross_check_test.cpp
  firmware/control/torque_estimator_test.cpp
  firmware/control/surface_follower_test.cpp
  firmware/control/plan_tracker_test.cpp
  firmware/control/tracking_stats_test.cpp
)
target_link_libraries(control_tests PRIVATE firmware_control kdl_reference)

# The supervisor's phases, each on its own.
softmpc_test(phase_tests firmware/phase/phases_test.cpp)
target_link_libraries(phase_tests PRIVATE firmware_phase)

# The firmware closed loop against the simulator (issue 6).
add_executable(closed_loop_tests firmware/app/closed_loop_test.cpp)
target_link_libraries(closed_loop_tests PRIVATE firmware_app kuka_sim_cell sysid_fit GTest::gtest
                                                GTest::gtest_main)
softmpc_target(closed_loop_tests)
gtest_discover_tests(closed_loop_tests DISCOVERY_TIMEOUT 60)

# The firmware's faults in the closed loop: each must end in a safe hold with the right cause.
add_executable(closed_loop_faults_tests firmware/app/closed_loop_faults_test.cpp)
target_link_libraries(closed_loop_faults_tests PRIVATE firmware_app kuka_sim_cell GTest::gtest
                                                       GTest::gtest_main)
softmpc_target(closed_loop_faults_tests)
gtest_discover_tests(closed_loop_faults_tests DISCOVERY_TIMEOUT 60)
# Under ThreadSanitizer (the tsan preset runs label "threads" only): the firmware on its control,
# planner and logger threads in a short closed loop, and the planner worker and the logger on
# their own. The release build runs the same tests under their discovered names.
if(SOFTMPC_SANITIZE STREQUAL "thread")
  add_test(NAME Threads.ClosedLoopOnTheFirmwaresThreads
           COMMAND closed_loop_faults_tests
                   --gtest_filter=ClosedLoopFaults.TheFirmwareOnItsThreadsTracksOrEndsSafelyOnItsPlan)
  add_test(NAME Threads.PlannerWorkerAndLogger
           COMMAND firmware_options_tests --gtest_filter=PlannerWorker*:Logger*)
  set_tests_properties(Threads.ClosedLoopOnTheFirmwaresThreads Threads.PlannerWorkerAndLogger
                       PROPERTIES LABELS threads TIMEOUT 600)
endif()

# Timing as the robot sees it, in the closed loop: the firmware's own stall against a late robot.
add_executable(closed_loop_timing_tests firmware/app/closed_loop_timing_test.cpp)
target_link_libraries(closed_loop_timing_tests PRIVATE firmware_app kuka_sim_cell GTest::gtest
                                                       GTest::gtest_main)
softmpc_target(closed_loop_timing_tests)
gtest_discover_tests(closed_loop_timing_tests DISCOVERY_TIMEOUT 60)

# The firmware executable: its command line (firmware/app/firmware_options), its summary, its
# real-time set-up and, on the process, --help and the usage status of bad options.
add_executable(firmware_options_tests firmware/app/firmware_options_test.cpp
                                      firmware/app/summary_json_test.cpp
                                      firmware/app/firmware_setup_test.cpp
                                      firmware/app/planner_worker_test.cpp
                                      firmware/app/logger_test.cpp)
target_link_libraries(firmware_options_tests PRIVATE firmware_app firmware_setup_json GTest::gtest
                                             GTest::gtest_main)
softmpc_target(firmware_options_tests)
gtest_discover_tests(firmware_options_tests DISCOVERY_TIMEOUT 60)
add_dependencies(firmware_options_tests firmware_main)
function(softmpc_firmware_exit name status output)
  add_test(NAME FirmwareExecutable.${name}
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:firmware_main> "-DARGS=${ARGN}"
                   -DEXPECT_STATUS=${status} "-DEXPECT_OUTPUT=${output}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/firmware/app/expect_exit.cmake)
endfunction()
softmpc_firmware_exit(Help 0 "usage: firmware.*--session-timeout" --help)
# The plan-corruption drill is a test seam (FirmwareOptions::plan_fault), not an option.
softmpc_firmware_exit(RejectsTheFaultDrillOption 2 "--corrupt-plans-after" --corrupt-plans-after 1)
softmpc_firmware_exit(RejectsBadOptions 2 "--task: circle, eight, line, probe, slide or a FILE.csv.*usage: firmware"
                      --task square)
# Set-up errors by kind (firmware/setup/setup_error.hpp): no robot session within the timeout is
# an unreachable robot (5), not a bad configuration (4) nor another error (1).
softmpc_firmware_exit(ReportsAnUnreachableRobot 5 "firmware: unreachable: no robot session"
                      --robot 127.0.0.1:9 --sensor 127.0.0.1:9 --fri-bind 127.0.0.1:0
                      --rdt-bind 127.0.0.1:0 --session-timeout 0.2 --planner inline
                      --rt-policy ignore --no-rt-threads)
# Any source accepted (issue 16, section 5) is never silent: a warning before anything runs.
softmpc_firmware_exit(WarnsWhenItAcceptsAnySource 5 "warning: --accept-any-source"
                      --accept-any-source --robot 127.0.0.1:9 --sensor 127.0.0.1:9
                      --fri-bind 127.0.0.1:0 --rdt-bind 127.0.0.1:0 --session-timeout 0.2
                      --planner inline --rt-policy ignore --no-rt-threads)
# By default the FRI socket binds config::link's KONI address, never every interface: on a
# machine without that interface it fails, naming the address.
softmpc_firmware_exit(BindsTheConfiguredInterfaceNotEvery 1
                      "FRI socket: bind 192[.]170[.]10[.]1:30200" --session-timeout 0.2
                      --planner inline --rt-policy ignore --no-rt-threads)
softmpc_firmware_exit(RejectsAnOfflineTaskLongerThanItsPlan 2
                      "--duration: the offline modes optimise at most" --mode offline --duration 30)

# The demo's scorer (tools/scripts/score_run.py) on a synthetic run with known scores.
add_test(NAME ScoreRun.ScoresASyntheticRun
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/score_run_test.py)

# The demo's --sim passes the plant's options to kuka_sim, but never one the demo sets itself.
if(TARGET demo)
  add_test(NAME DemoExecutable.RejectsASimOptionItSetsItself
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:demo>
                   "-DARGS=--sim;--contact mujoco --robot 1.2.3.4:5"
                   -DEXPECT_STATUS=2 "-DEXPECT_OUTPUT=--sim: --robot is set by the demo itself"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/firmware/app/expect_exit.cmake)
endif()

# The paper's tracking grid, quick (tools/experiments/grid.py --quick): the 18 runs of the demo
# in lockstep, 5 s each; every run completes, force control beats the open loop on force and
# MPC + FC beats offline + FC on path and force under pulsation (10 % margin), mpc_fc meets
# its targets. Label grid: not in the asan preset, whose closed-loop tests cover the same code.
if(TARGET demo)
  add_test(NAME ExperimentsGrid.QuickGridShowsThePapersOrdering
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/experiments/grid.py --quick
                   --check --margin 0.1 --build-dir ${PROJECT_BINARY_DIR}
                   --out ${CMAKE_CURRENT_BINARY_DIR}/experiments_quick)
  set_tests_properties(ExperimentsGrid.QuickGridShowsThePapersOrdering
                       PROPERTIES LABELS grid PROCESSORS 2 TIMEOUT 900)
  # The same grid on MuJoCo's own soft contact (issue 16): a plant the planner was not written
  # against keeps the ordering and the targets.
  add_test(NAME ExperimentsGrid.QuickGridOnMujocoContactShowsThePapersOrdering
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/experiments/grid.py --quick
                   --check --margin 0.1 --contact mujoco --build-dir ${PROJECT_BINARY_DIR}
                   --out ${CMAKE_CURRENT_BINARY_DIR}/experiments_quick_mujoco)
  set_tests_properties(ExperimentsGrid.QuickGridOnMujocoContactShowsThePapersOrdering
                       PROPERTIES LABELS grid PROCESSORS 2 TIMEOUT 900)
endif()

# The grid's checks and tables (tools/experiments/grid.py) on synthetic rows with known verdicts.
add_test(NAME ExperimentsGrid.ChecksAndTablesOfSyntheticRuns
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/grid_test.py)

# The soak (tools/soak/soak.py): its aggregation and verdict on synthetic summaries, and with the
# demo two short lockstep runs end to end (its figures summed and its exit status, not a timing
# goal: timing is what the real-time soak measures). Label soak: the end-to-end run is cheap
# (about a minute) but spawns the demo's two processes.
add_test(NAME Soak.AggregatesSyntheticRuns
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/soak_test.py Aggregation)
if(TARGET demo)
  add_test(NAME Soak.ShortLockstepRun
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/soak_test.py
                   --demo $<TARGET_FILE:demo> ShortLockstepRun)
  set_tests_properties(Soak.ShortLockstepRun PROPERTIES LABELS soak PROCESSORS 2 TIMEOUT 600)
endif()

# The report (tools/report/report.py) from the checked-in outputs of a quick run
# (tools/report/quick_run): it builds and every figure it names exists.
add_test(NAME Report.BuildsFromTheCheckedInQuickRun
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/report_test.py)

# The identification figure (tools/scripts/plot_sysid.py) from synthetic sysid --plot-data files.
add_test(NAME PlotSysid.DrawsTheFitFigure
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/plot_sysid_test.py)

# The install target: `cmake --install` into an empty prefix puts every deployable part there
# (bin/, share/softmpc/, include/softmpc/config) and the installed executables run.
add_test(NAME Install.PutsTheDeployablePartsUnderThePrefix
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install_check_prefix
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DCONFIG=$<CONFIG>
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
set_tests_properties(Install.PutsTheDeployablePartsUnderThePrefix PROPERTIES TIMEOUT 60)
