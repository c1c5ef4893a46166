# The simulator's link sides (issue 5): the KUKA controller's FRI side and the ATI box's RDT side
# as pure state machines, fault injection, and the socket owner with its two clocks. Kept apart
# from kuka_sim/CMakeLists.txt (the MuJoCo plant) so that the links build and test without
# MuJoCo.
add_library(kuka_sim_link STATIC kuka_sim/fri_robot_side.cpp kuka_sim/rdt_sensor_side.cpp
                                 kuka_sim/faults.cpp kuka_sim/sim_link.cpp)
target_link_libraries(kuka_sim_link PUBLIC firmware_link firmware_setup rt config)
target_include_directories(kuka_sim_link PUBLIC ${PROJECT_SOURCE_DIR})
softmpc_target(kuka_sim_link)
