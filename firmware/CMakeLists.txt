# The deployable controller (links, control law, supervisor, threads, main) composes planner and
# rt. So far it holds the robot and sensor links' codecs (firmware/link, issue 5).

# Wire codecs and client sessions of the KUKA FRI 1.x and ATI RDT links: no heap in the loop,
# no exceptions, no planner.
add_library(firmware_link STATIC link/fri_codec.cpp link/rdt_codec.cpp link/fri_session.cpp
                             link/rdt_client.cpp link/answer_timing.cpp)
target_link_libraries(firmware_link PUBLIC rt config)
target_include_directories(firmware_link PUBLIC ${PROJECT_SOURCE_DIR})
softmpc_target(firmware_link)
if(SOFTMPC_BUILD_FUZZ)
  # Coverage feedback for libFuzzer inside the decoders, and their memory checked (tools/fuzz).
  target_compile_options(firmware_link PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
endif()

# The control loop's estimator and control law (firmware/control): pure units, no clock, no
# heap in the loop, no exceptions.
add_library(firmware_control STATIC control/estimator.cpp control/control_law.cpp
                                    control/command_limiter.cpp
                                    control/pressing_torque.cpp control/surface_tracker.cpp
                                    control/surface_follower.cpp control/plan_tracker.cpp
                                    control/tracking_stats.cpp
                                    control/force_cross_check.cpp
                                    control/torque_estimator.cpp control/low_pass.cpp)
target_link_libraries(firmware_control PUBLIC planner config)
target_include_directories(firmware_control PUBLIC ${PROJECT_SOURCE_DIR})
softmpc_target(firmware_control)

# The moves outside tracking (approach, descent, retract): straight tip lines, per-cycle IK.
add_library(firmware_motion STATIC motion/linear_motion.cpp)
target_link_libraries(firmware_motion PUBLIC planner config)
target_include_directories(firmware_motion PUBLIC ${PROJECT_SOURCE_DIR})
softmpc_target(firmware_motion)

# The supervisor's phases (firmware/phase): each makes the law's reference for its cycles from
# what it needs, pure units over the control units and the moves.
add_library(firmware_phase STATIC phase/moves.cpp phase/settle.cpp phase/track.cpp
                                  phase/force_hold.cpp)
target_link_libraries(firmware_phase PUBLIC firmware_control firmware_motion planner config)
target_include_directories(firmware_phase PUBLIC ${PROJECT_SOURCE_DIR})
softmpc_target(firmware_phase)

add_library(firmware INTERFACE)
target_link_libraries(firmware INTERFACE planner rt firmware_link firmware_motion)
target_link_libraries(firmware INTERFACE firmware_control)

# The safety supervisor: a pure state machine stepped by the control thread (time passed in, no
# heap, no exceptions).
add_library(firmware_supervisor STATIC supervisor/supervisor.cpp)
target_link_libraries(firmware_supervisor PUBLIC config firmware_link)
target_include_directories(firmware_supervisor PUBLIC ${PROJECT_SOURCE_DIR})
softmpc_target(firmware_supervisor)
target_link_libraries(firmware INTERFACE firmware_supervisor)

# The firmware's composition (firmware/app): the control core (one cycle composed of the pieces
# above), the task it runs, the planner worker, the CSV logger and the threads that run them.
add_library(firmware_app STATIC app/control_core.cpp app/task_spec.cpp app/planner_worker.cpp
                            app/logger.cpp app/path_csv.cpp app/firmware.cpp
                            app/summary_json.cpp)
target_link_libraries(firmware_app PUBLIC firmware_phase firmware_control firmware_supervisor
                                          firmware_motion firmware_link planner rt config)
target_include_directories(firmware_app PUBLIC ${PROJECT_SOURCE_DIR})
softmpc_target(firmware_app)
target_link_libraries(firmware INTERFACE firmware_app)

# The one command-line parser of the firmware and the tools (setup/command_line, on CLI11): set-up code only.
add_library(firmware_setup STATIC setup/command_line.cpp)
target_link_libraries(firmware_setup PRIVATE CLI11::CLI11)
target_include_directories(firmware_setup PUBLIC ${PROJECT_SOURCE_DIR})
softmpc_target(firmware_setup)
# The JSON the firmware and the tools write and read outside the loops (setup/json.hpp).
add_library(firmware_setup_json INTERFACE)
target_link_libraries(firmware_setup_json INTERFACE nlohmann_json::nlohmann_json)
target_include_directories(firmware_setup_json INTERFACE ${PROJECT_SOURCE_DIR})

# The firmware's command line (app/firmware_options) and the executable `firmware` (main.cpp);
# the target is firmware_main because the INTERFACE library above is called firmware.
target_sources(firmware_app PRIVATE app/firmware_options.cpp)
target_link_libraries(firmware_app PUBLIC firmware_setup PRIVATE firmware_setup_json)
add_executable(firmware_main main.cpp)
target_link_libraries(firmware_main PRIVATE firmware_app)
set_target_properties(firmware_main PROPERTIES OUTPUT_NAME firmware)
softmpc_target(firmware_main)

# Installed as bin/firmware (it reads no data files: everything it needs is compiled in).
install(TARGETS firmware_main RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
