include(GoogleTest)

# softmpc_test(<name> <sources...>): one gtest executable per test group, registered with ctest.
function(softmpc_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE planner rt GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  softmpc_target(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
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
)
softmpc_test(rt_tests
  rt/alloc_counter_test.cpp
)
