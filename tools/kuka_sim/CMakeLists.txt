# The MuJoCo plant of the KUKA simulator (issue 5): arm, F/T sensor, tool and soft pad with an
# explicit contact law. The FRI/RDT servers and the simulator's main link against it.
add_library(kuka_sim_plant STATIC plant.cpp)
target_link_libraries(kuka_sim_plant PUBLIC config mujoco::mujoco)
target_include_directories(kuka_sim_plant PUBLIC ${PROJECT_SOURCE_DIR})
# Where the model lives, for tests and tools run from the build tree.
target_compile_definitions(kuka_sim_plant
                           PUBLIC SOFTMPC_KUKA_SIM_MODEL="${CMAKE_CURRENT_SOURCE_DIR}/model/iiwa14_kuka_sim.xml")
softmpc_target(kuka_sim_plant)

# A smoke run of the plant alone (no links): press, slide, pulse; prints forces and speed.
add_executable(kuka_sim_plant_demo plant_demo.cpp)
target_link_libraries(kuka_sim_plant_demo PRIVATE kuka_sim_plant)
softmpc_target(kuka_sim_plant_demo)

# The simulated cell (plant + links + clocks + ground truth) and its command line, as a library
# so that the end-to-end tests run it in-process, and the kuka_sim executable.
add_library(kuka_sim_cell STATIC simulator.cpp options.cpp random_start.cpp)
target_link_libraries(kuka_sim_cell PUBLIC kuka_sim_plant kuka_sim_link PRIVATE firmware_setup_json)
softmpc_target(kuka_sim_cell)

add_executable(kuka_sim main.cpp)
target_link_libraries(kuka_sim PRIVATE kuka_sim_cell)
softmpc_target(kuka_sim)

# Installed as bin/kuka_sim with its MJCF model(s) in share/softmpc/model. The executable's
# default model is the source tree's (SOFTMPC_KUKA_SIM_MODEL above): an installed kuka_sim
# without the source tree needs --model P/share/softmpc/model/iiwa14_kuka_sim.xml.
file(GLOB kuka_sim_models CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/model/*.xml)
install(TARGETS kuka_sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${kuka_sim_models} DESTINATION ${CMAKE_INSTALL_DATADIR}/softmpc/model)
