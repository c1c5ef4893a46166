#pragma once
// The plan the control law executes is the planner's (planner/mpc/plan.hpp): its types under the
// firmware's control namespace.

#include "planner/mpc/plan.hpp"

namespace firmware::control {

using planner::mpc::FeedbackGain;
using planner::mpc::kMpcKnots;
using planner::mpc::kNq;
using planner::mpc::kNsPerSecond;
using planner::mpc::kNu;
using planner::mpc::kNx;
using planner::mpc::MpcPlan;
using planner::mpc::Plan;
using planner::mpc::PlanSample;
using planner::mpc::PlanSampleStatus;
using planner::mpc::PlanSource;
using planner::mpc::samplePlan;
using planner::mpc::secondsToNs;
using planner::mpc::VecQ;
using planner::mpc::VecU;
using planner::mpc::VecX;

}  // namespace firmware::control
