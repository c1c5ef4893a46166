# Pure math: models, (later) the optimal control problem, solvers and MPC. Depends on config only.
add_library(planner STATIC
  model/hertz.cpp
  model/contact_model.cpp
  model/robot_model.cpp
  model/kinematics.cpp
  model/dynamics.cpp
  model/dynamics_derivatives.cpp
  model/contact_point_motion.cpp
  model/coupled_dynamics.cpp
  model/continuous_linearization.cpp
  model/contact_constraint.cpp
  reference/path.cpp
  reference/periodic_spline.cpp
  reference/force_profile.cpp
  reference/horizon.cpp
  ocp/cost.cpp
  ocp/projection.cpp
  ocp/knot_projection.cpp
  ocp/pose_residual.cpp
  mpc/task_posture.cpp
)
target_link_libraries(planner PUBLIC config)
softmpc_target(planner)
