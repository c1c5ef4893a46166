#pragma once
// The customer's settings, all of them: this header only includes one header per room, each in
// SI units and checked by static_asserts so that an invalid value fails to compile. Edit a value
// in its room's header and rebuild:
//   robot.hpp       the arm and its tool: kinematics, inertias, limits (config::robot)
//   contact.hpp     the soft surface: Hertz, friction, smoothing (config::contact)
//   task.hpp        force, paths, profiles, start posture; the identification tasks
//                   (config::task, config::sysid)
//   planner.hpp     horizon, the offline whole-task plan, the MPC's rates and caps
//                   (config::horizon, config::offline, config::mpc)
//   ocp.hpp         cost weights, force bounds, the dynamics' friction solve, the penalty
//                   baseline (config::cost, config::integration, config::penalty)
//   solver.hpp      IK, iLQR, projection and ADMM caps and tolerances (config::ik, config::ilqr,
//                   config::projection, config::admm)
//   link.hpp        robot and F/T links: addresses, ports, the Sunrise application's FRI
//                   period and joint impedance, calibration, timeouts (config::link)
//   control.hpp     the control loop: period, filters, force control, feedback, limits
//   motion.hpp      approach, descent, retract moves
//   supervisor.hpp  the safety supervisor's thresholds
//   firmware.hpp    the controller process: threads, CPUs, rings
// The tools' own settings (simulator, its links, Ipopt baseline, jitter test, identification
// fits) are in config/tools/; nothing of the firmware includes them.

#include "config/contact.hpp"
#include "config/control.hpp"
#include "config/firmware.hpp"
#include "config/link.hpp"
#include "config/motion.hpp"
#include "config/ocp.hpp"
#include "config/planner.hpp"
#include "config/robot.hpp"
#include "config/solver.hpp"
#include "config/supervisor.hpp"
#include "config/task.hpp"
