# Mutations of the real configuration headers that must fail to compile: at least one per
# static_assert in config/ (ConfigHeader.EveryCheckHasAMutation checks that none is missing).
# softmpc_config_rejects(<name> <header> <from> <to> <expected static_assert message part>)
set(softmpc_config_expects_file ${CMAKE_CURRENT_BINARY_DIR}/config_mutations/expects.txt)
file(WRITE ${softmpc_config_expects_file} "")
function(softmpc_config_rejects name header from to expect)
  add_test(NAME ConfigHeader.Rejects${name}
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/config_mutations/${name}
                   -DCXX=${CMAKE_CXX_COMPILER} -DHEADER=${header} "-DFROM=${from}" "-DTO=${to}"
                   "-DEXPECT=${expect}" -P ${CMAKE_CURRENT_SOURCE_DIR}/config/compile_fail.cmake)
  file(APPEND ${softmpc_config_expects_file} "${expect}\n")
endfunction()

# robot.hpp
softmpc_config_rejects(SixJoints config/robot.hpp "kNq = 7;" "kNq = 6;" "the iiwa has seven joints")
softmpc_config_rejects(UnorderedJointLimits config/robot.hpp "deg(-120), deg(120), deg(85)"
                       "deg(130), deg(120), deg(85)" "robot: masses, inertias and limits")
softmpc_config_rejects(MasslessLink config/robot.hpp "6.35, {0.0003" "0.0, {0.0003"
                       "robot: masses")
softmpc_config_rejects(ZeroTipRadius config/robot.hpp ".tip_radius = 0.015," ".tip_radius = 0.0,"
                       "tip radius positive")
softmpc_config_rejects(ZeroGravity config/robot.hpp "kGravity{0.0, 0.0, -9.81}"
                       "kGravity{0.0, 0.0, 0.0}" "robot: gravity vector")

# contact.hpp
softmpc_config_rejects(PoissonRatioOfOneHalf config/contact.hpp "kPoisson = 0.49;"
                       "kPoisson = 0.5;" "nu < 0.5")
softmpc_config_rejects(NonPositiveModulus config/contact.hpp "kYoungModulus = 50e3;"
                       "kYoungModulus = -50e3;" "E > 0")
softmpc_config_rejects(NonUnitNormal config/contact.hpp "kNormal{0.0, 0.0, 1.0}"
                       "kNormal{0.0, 0.0, 2.0}" "|n| = 1")

# task.hpp
softmpc_config_rejects(NoDesiredForce config/task.hpp "kNormalForce = 3.0;" "kNormalForce = 0.0;"
                       "task: the desired normal force presses")
softmpc_config_rejects(ZeroCirclePeriod config/task.hpp "kCirclePeriod = 20.0;"
                       "kCirclePeriod = 0.0;" "task: path sizes, periods and axis")
softmpc_config_rejects(PathAxisAlongTheNormal config/task.hpp "kPathAxis{1.0, 0.0, 0.0}"
                       "kPathAxis{0.0, 0.0, 1.0}" "task: kPathAxis must not be along")
softmpc_config_rejects(ForceSineReleasing config/task.hpp "kForceSineAmplitude = 1.0;"
                       "kForceSineAmplitude = 3.0;" "task: force profiles stay pressing")
softmpc_config_rejects(ZeroProbeFrequency config/task.hpp "kProbeFrequency = 0.2;"
                       "kProbeFrequency = 0.0;" "sysid: the probe presses")
softmpc_config_rejects(NoSlideCycles config/task.hpp "kSlideCycles = 2;" "kSlideCycles = 0;"
                       "sysid: the slide presses")
# The identification tasks against the fit's contact threshold (config/tools/sysid.hpp).
softmpc_config_rejects(ProbeBelowTheFitsContactForce config/task.hpp
                       "kProbeForceAmplitude = 3.0;" "kProbeForceAmplitude = 3.4;"
                       "sysid: the probe keeps contact")
softmpc_config_rejects(SlideBelowTheFitsContactForce config/task.hpp
                       "kSlideForceAmplitude = 1.5;" "kSlideForceAmplitude = 3.4;"
                       "sysid: the slide keeps contact")

# planner.hpp
softmpc_config_rejects(NoRtiStartIterations config/planner.hpp "kStartIterations = 400;"
                       "kStartIterations = 0;" "rti: the first plan's cap")
softmpc_config_rejects(RtiMaxRateBelowTheFloor config/planner.hpp "kMaxRate = 0.0;"
                       "kMaxRate = 10.0;" "rti: rates at least the MPC's floor")
softmpc_config_rejects(RtiInlineRateBelowTheFloor config/planner.hpp "kInlineRate = 1000.0;"
                       "kInlineRate = 10.0;" "rti: rates at least the MPC's floor")
softmpc_config_rejects(NoMpcPollPeriod config/planner.hpp "kPollPeriod = 0.0005;"
                       "kPollPeriod = 0.0;" "mpc: the poll period")
softmpc_config_rejects(NoRtiPollPeriod config/planner.hpp "kPollPeriod = 0.0001;"
                       "kPollPeriod = 0.0;" "rti: the poll period")
softmpc_config_rejects(NoRtiTrustRegion config/planner.hpp "kMaxControlStep = 0.5;"
                       "kMaxControlStep = 0.0;" "rti: the trust region")
softmpc_config_rejects(ZeroTimeStep config/planner.hpp "kDt = 0.02;" "kDt = 0.0;"
                       "horizon: dt and N positive")
softmpc_config_rejects(OfflinePlanShorterThanAHorizon config/planner.hpp "kKnots = 1000;"
                       "kKnots = 10;" "offline: the whole task is at least one horizon")
softmpc_config_rejects(SolveDelayBeyondTheHorizon config/planner.hpp
                       "kExpectedSolveTime = 0.005;" "kExpectedSolveTime = 2.0;"
                       "mpc: the solve delay fits in the horizon")
softmpc_config_rejects(NoArrivalWindow config/planner.hpp "kArrivalWindow = 16;"
                       "kArrivalWindow = 0;" "mpc: the arrival window")
softmpc_config_rejects(PlanDelayFloorAboveTheExpected config/planner.hpp
                       "kMinPlanDelay = 0.001;" "kMinPlanDelay = 0.01;"
                       "mpc: the plan delay bounds hold the expected one")
softmpc_config_rejects(PlanDelayBeyondTheHorizon config/planner.hpp "kMaxPlanDelay = 0.019;"
                       "kMaxPlanDelay = 2.0;" "mpc: the longest plan delay fits in the horizon")
softmpc_config_rejects(PlanDelayBeyondTheFeedbackAge config/planner.hpp "kMaxPlanDelay = 0.019;"
                       "kMaxPlanDelay = 0.03;"
                       "control: no plan planned for a later arrival than the control thread")
softmpc_config_rejects(NoPlanFeedbackAge config/control.hpp "kMaxPlanFeedbackAge = 0.019;"
                       "kMaxPlanFeedbackAge = 0.0;" "control: the plan feedback age bound positive")
softmpc_config_rejects(PlanDelayBeyondTheHeartbeat config/planner.hpp "kMaxPlanDelay = 0.019;"
                       "kMaxPlanDelay = 0.06;"
                       "supervisor: a planner too late to steer by is not yet a stalled one")
softmpc_config_rejects(MpcMaxRateBelowMinRate config/planner.hpp "kMaxRate = 200.0;"
                       "kMaxRate = 10.0;" "mpc: rates")
softmpc_config_rejects(NoMpcDdpIterations config/planner.hpp "kDdpIterations = 3;"
                       "kDdpIterations = 0;" "mpc: solve caps")

# ocp.hpp
softmpc_config_rejects(EmptyForceBounds config/ocp.hpp "kNormalForceMax = 15.0;"
                       "kNormalForceMax = 0.0;" "cost: force bounds")
softmpc_config_rejects(NegativeTerminalScale config/ocp.hpp "kTerminalScale = 10.0;"
                       "kTerminalScale = -1.0;" "cost: weights are non-negative")
softmpc_config_rejects(FrictionArmijoOfOne config/ocp.hpp "kFrictionArmijo = 1e-4;"
                       "kFrictionArmijo = 1.0;" "integration: Newton caps")
softmpc_config_rejects(ZeroContactPenalty config/ocp.hpp "kContact = 1e4;" "kContact = 0.0;"
                       "penalty: weights positive")

# solver.hpp
softmpc_config_rejects(ZeroIkTolerance config/solver.hpp "kTolerance = 1e-12;"
                       "kTolerance = 0.0;" "ik: cap, damping, tolerance")
softmpc_config_rejects(ZeroIkStepTolerance config/solver.hpp "kStepTolerance = 1e-7;"
                       "kStepTolerance = 0.0;" "ik: block caps and tolerances")
softmpc_config_rejects(RegularizationFactorOfOne config/solver.hpp
                       "kRegularizationFactor = 10.0;" "kRegularizationFactor = 1.0;"
                       "ilqr: caps, tolerances and regularisation ordered")
softmpc_config_rejects(RtiCostShrinking config/solver.hpp "kRtiCostGrowth = 10.0;"
                       "kRtiCostGrowth = 0.5;" "ilqr: caps, tolerances and regularisation ordered")
softmpc_config_rejects(NoBoxQpIterations config/solver.hpp "kBoxQpIterations = 50;"
                       "kBoxQpIterations = 0;" "projection: box QP cap")
softmpc_config_rejects(NegativeInitialStateTolerance config/solver.hpp
                       "kInitialStateTolerance = 1e-3;" "kInitialStateTolerance = -1e-3;"
                       "projection: initial state tolerance")
softmpc_config_rejects(ZeroTorquePenalty config/solver.hpp "kRhoTorque = 1e-2;"
                       "kRhoTorque = 0.0;" "admm: penalties positive")
softmpc_config_rejects(NegativeRelativeTolerance config/solver.hpp "kRelativeTolerance = 0.0;"
                       "kRelativeTolerance = -1.0;" "admm: tolerances")
softmpc_config_rejects(NoAdmmMpcDdpIterations config/solver.hpp "kMpcDdpIterations = 1;"
                       "kMpcDdpIterations = 0;" "admm: caps")
softmpc_config_rejects(BalanceFactorOfOne config/solver.hpp "kBalanceFactor = 2.0;"
                       "kBalanceFactor = 1.0;" "admm: residual balancing")
softmpc_config_rejects(RelaxationOfTwo config/solver.hpp "kRelaxation = 1.0;"
                       "kRelaxation = 2.0;" "admm: over-relaxation in (0, 2)")

# link.hpp
softmpc_config_rejects(MalformedRobotAddress config/link.hpp "192.170.10.2" "192.170.10.256"
                       "link: addresses")
softmpc_config_rejects(FtTorqueRangeBeyondTheCounts config/link.hpp
                       "kFtTorqueRange{5.0, 5.0, 5.0}" "kFtTorqueRange{5.0, 5.0, 5000.0}"
                       "link: F/T ranges positive and within a record's 32-bit counts")
softmpc_config_rejects(ForceLimitBeyondTheFtRange config/link.hpp
                       "kFtForceRange{145.0, 145.0, 290.0}" "kFtForceRange{145.0, 8.0, 290.0}"
                       "link: the force limit within the F/T's range")
softmpc_config_rejects(FtFaultConfirmedAfterTheDataIsStale config/link.hpp
                       "kFtFaultRecords = 3;" "kFtFaultRecords = 30;"
                       "link: RDT sequence jumps and fault confirmation")
softmpc_config_rejects(FriSendPeriodOfThree config/link.hpp "kFriSendPeriodMs = 1;"
                       "kFriSendPeriodMs = 3;" "link: FRI sendPeriod of 1, 2, 5 or 10 ms")
softmpc_config_rejects(NegativeRobotJointDamping config/link.hpp
                       "kFriJointDamping{20, 20, 10, 10, 4, 2, 2}"
                       "kFriJointDamping{20, 20, 10, 10, 4, 2, -2}"
                       "link: the robot's joint impedance non-negative")
softmpc_config_rejects(RdtPortZero config/link.hpp "kRdtPort = 49152;" "kRdtPort = 0;"
                       "link: ports in 1..65535")
softmpc_config_rejects(ZeroCountsPerForce config/link.hpp "kCountsPerForce = 1e6;"
                       "kCountsPerForce = 0.0;" "link: counts per unit")
softmpc_config_rejects(NegativeRdtSampleCount config/link.hpp "kRdtSampleCount = 0;"
                       "kRdtSampleCount = -1;" "link: RDT sample count >= 0")
softmpc_config_rejects(ZeroFriReceiveTimeout config/link.hpp "kFriReceiveTimeout = 0.05;"
                       "kFriReceiveTimeout = 0.0;" "link: timeouts positive")
softmpc_config_rejects(RdtPollDrainsNothing config/link.hpp "kRdtMaxDrainPerPoll = 64;"
                       "kRdtMaxDrainPerPoll = 0;" "link: an RDT poll drains at least one")
softmpc_config_rejects(FriBindsEveryInterface config/link.hpp "192.170.10.1" "0.0.0.0"
                       "link: bind one interface")
softmpc_config_rejects(ZeroFriTimeJump config/link.hpp "kFriMaxTimeJump = 0.05;"
                       "kFriMaxTimeJump = 0.0;" "link: FRI time jump tolerance positive")
softmpc_config_rejects(RdtStartRetriesBeyondItsTimeout config/link.hpp
                       "kRdtStartTimeout = 1.0;" "kRdtStartTimeout = 0.5;"
                       "link: RDT start tried at least once")
softmpc_config_rejects(EveryRdtStatusBitAWarning config/link.hpp
                       "kRdtStatusWarningMask = 0x00000000U;"
                       "kRdtStatusWarningMask = 0xFFFFFFFFU;" "link: RDT status bits that fault")
softmpc_config_rejects(FrozenSooner config/link.hpp "kFtFrozenTimeout = 0.05;"
                       "kFtFrozenTimeout = 0.005;" "link: a frozen sensor is judged")
softmpc_config_rejects(RdtLossBoundBeyondItsWindow config/link.hpp
                       "kRdtMaxMissingPerWindow = 50;" "kRdtMaxMissingPerWindow = 1000;"
                       "link: RDT loss bound below its window")
softmpc_config_rejects(TareResidualAboveContact config/link.hpp "kFtTareMaxResidual = 0.15;"
                       "kFtTareMaxResidual = 0.5;" "link: tare residual positive")
softmpc_config_rejects(CommandTimeoutWithinAPeriod config/link.hpp
                       "kRobotCommandTimeout = 0.005;" "kRobotCommandTimeout = 0.001;"
                       "link: the robot's command timeout beyond one answer period")
softmpc_config_rejects(StallLimitBeyondTheCommandTimeout config/link.hpp
                       "kControlStallLimit = 0.001;" "kControlStallLimit = 0.006;"
                       "link: control stall limit positive")
softmpc_config_rejects(RobotLateWithinAPeriod config/link.hpp "kRobotLateLimit = 0.0015;"
                       "kRobotLateLimit = 0.0005;" "link: robot late limit beyond one send period")
softmpc_config_rejects(NoLateAnswerEvents config/link.hpp "kLateAnswerEvents = 64;"
                       "kLateAnswerEvents = 0;" "link: at least one late answer recorded")

# control.hpp
softmpc_config_rejects(ControlPeriodOffTheFriPeriod config/control.hpp "kPeriod = 0.001;"
                       "kPeriod = 0.002;" "control: the period is the FRI answer period")
softmpc_config_rejects(VelocityCutoffAboveNyquist config/control.hpp "kVelocityCutoff = 50.0;"
                       "kVelocityCutoff = 600.0;" "control: filter cutoffs positive")
softmpc_config_rejects(NoTareSamples config/control.hpp "kTareSamples = 500;"
                       "kTareSamples = 0;" "control: tare count, gap beyond a period")
softmpc_config_rejects(ForceControlFasterThanControl config/control.hpp
                       "kForceControlRate = 100.0;" "kForceControlRate = 2000.0;"
                       "control: the force-control rate is at most the control rate")
softmpc_config_rejects(NoPlanLateness config/control.hpp "kMaxPlanLateness = 0.010;"
                       "kMaxPlanLateness = 0.0;" "control: the plan lateness bound positive")
softmpc_config_rejects(NegativePathGain config/control.hpp "kPathGain = 2000.0;"
                       "kPathGain = -500.0;" "control: path-correction gains and clamps")
softmpc_config_rejects(NegativePathDamping config/control.hpp "kPathDamping = 150.0;"
                       "kPathDamping = -1.0;" "control: path-correction gains and clamps")
softmpc_config_rejects(PathIntegralOutsideItsCorrection config/control.hpp
                       "kPathCorrectionMax = 3.0;" "kPathCorrectionMax = 1.0;"
                       "the integral within the correction")
softmpc_config_rejects(InnovationGateNarrowerThanACycle config/control.hpp
                       "kSurfaceInnovationGate = 0.002;" "kSurfaceInnovationGate = 0.00001;"
                       "the innovation gate wider than a cycle's motion")
softmpc_config_rejects(InnovationGateHeldNoTime config/control.hpp "kSurfaceGateHold = 0.05;"
                       "kSurfaceGateHold = 0.0;" "its hold and the start's slope span")
softmpc_config_rejects(StartSlopeOverNoTime config/control.hpp "kSurfaceStartSpan = 0.003;"
                       "kSurfaceStartSpan = 0.0;" "the start's slope span at least a cycle")
softmpc_config_rejects(NegativeNormalDamping config/control.hpp "kNormalDamping = 200.0;"
                       "kNormalDamping = -1.0;" "control: the normal damper's gain and clamp")
softmpc_config_rejects(CommandFasterThanTheSpeedFault config/control.hpp
                       "kCommandSpeedFraction = 0.5;" "kCommandSpeedFraction = 0.8;"
                       "q_cmd's speed below the supervisor's joint-speed fault")
softmpc_config_rejects(JointStepWithinTheSpeedLimit config/control.hpp
                       "kJointStepSpeedFactor = 2.0;" "kJointStepSpeedFactor = 0.5;"
                       "the joint-step bound above the speed limit")
softmpc_config_rejects(NoJointStepRefusal config/control.hpp "kJointStepMaxRejects = 5;"
                       "kJointStepMaxRejects = 0;" "at least one refusal")
softmpc_config_rejects(NegativeForceGain config/control.hpp "kForceGain = 0.5;"
                       "kForceGain = -0.5;" "control: force-control gains and clamps")
softmpc_config_rejects(NegativePlanGainScale config/control.hpp "kPlanGainScale = 1.0;"
                       "kPlanGainScale = -1.0;" "control: feedback gains non-negative")
softmpc_config_rejects(SurfaceBandwidthNearTheControlRate config/control.hpp
                       "kSurfaceBandwidth = 12.0;" "kSurfaceBandwidth = 60.0;"
                       "control: surface observer bandwidth")
softmpc_config_rejects(TorqueLimitAboveTauMax config/control.hpp "kTorqueLimitFraction = 0.8;"
                       "kTorqueLimitFraction = 1.2;" "control: torque limit a fraction")
softmpc_config_rejects(CommandBandTooWide config/control.hpp "0.05,  0.05,  0.05};"
                       "0.05,  0.05,  0.5};" "control: the command band positive")
softmpc_config_rejects(CommandFasterThanTheJoints config/control.hpp
                       "kCommandSpeedFraction = 0.5;" "kCommandSpeedFraction = 1.5;"
                       "control: command speed a fraction")
softmpc_config_rejects(NoPlanLead config/control.hpp "kMaxPlanLead = 0.1;" "kMaxPlanLead = 0.0;"
                       "control: the plan lead bound")
softmpc_config_rejects(NoCommandJointMargin config/control.hpp
                       "kCommandJointMargin = deg(3.0);" "kCommandJointMargin = deg(0.0);"
                       "control: the command's joint-limit margin")

# planner.hpp (first plan)
softmpc_config_rejects(StartPlanBudgetBelowAReplan config/planner.hpp "kStartPlanBudget = 0.5;"
                       "kStartPlanBudget = 0.001;" "mpc: the cold first solve")

# motion.hpp
softmpc_config_rejects(NoRetractDistance config/motion.hpp "kRetractDistance = 0.03;"
                       "kRetractDistance = 0.0;" "motion: heights, distances and speeds")
softmpc_config_rejects(ZeroReachTolerance config/motion.hpp "kReachTolerance = 2e-4;"
                       "kReachTolerance = 0.0;" "motion: IK damping and tolerance")
softmpc_config_rejects(FastDescent config/motion.hpp "kDescentSpeed = 0.01;"
                       "kDescentSpeed = 0.1;" "motion: speeds within what a cell")
softmpc_config_rejects(NegativePressStartForce config/motion.hpp "kPressStartForce = 1.0;"
                       "kPressStartForce = -1.0;" "motion: IK damping and tolerance")
softmpc_config_rejects(PressStartBelowTheObserver config/motion.hpp "kPressStartForce = 1.0;"
                       "kPressStartForce = 0.3;" "control: the press starts at a force")

# supervisor.hpp
softmpc_config_rejects(RetractForceTimeTooShortToLift config/supervisor.hpp
                       "kRetractForceTime = 1.0;" "kRetractForceTime = 0.5;"
                       "the retract's force time lifts it")
softmpc_config_rejects(FtDisagreementNoTime config/supervisor.hpp
                       "kFtDisagreementTime = 0.2;" "kFtDisagreementTime = 0.0;"
                       "the F/T cross-check's bound and time positive")
softmpc_config_rejects(ExternalTorqueSignNotASign config/link.hpp
                       "kExternalTorqueSign = -1.0;" "kExternalTorqueSign = -0.5;"
                       "the external torque's sign is +1 or -1")
softmpc_config_rejects(JointSpeedFractionAboveOne config/supervisor.hpp
                       "kJointSpeedFraction = 0.75;" "kJointSpeedFraction = 1.5;"
                       "supervisor: joint-speed and retract-margin fractions")
softmpc_config_rejects(RetractMarginFractionZero config/supervisor.hpp
                       "kRetractMarginFraction = 0.5;" "kRetractMarginFraction = 0.0;"
                       "supervisor: joint-speed and retract-margin fractions")
softmpc_config_rejects(TipSpeedBelowTheApproach config/supervisor.hpp "kMaxTipSpeed = 0.25;"
                       "kMaxTipSpeed = 0.01;" "supervisor: the speed bounds above")
softmpc_config_rejects(ContactNormalSpeedBelowTheDescent config/supervisor.hpp
                       "kMaxContactNormalSpeed = 0.1;" "kMaxContactNormalSpeed = 0.005;"
                       "supervisor: the speed bounds above")
softmpc_config_rejects(TangentialLimitBelowTheFriction config/supervisor.hpp
                       "kTangentialForceLimit = 5.0;" "kTangentialForceLimit = 4.0;"
                       "supervisor: the tangential limit above the pad's friction")
softmpc_config_rejects(ToolTorqueLimitZero config/supervisor.hpp "kToolTorqueLimit = 0.3;"
                       "kToolTorqueLimit = 0.0;" "supervisor: the tool-torque limit positive")
softmpc_config_rejects(ForceLimitAtTheTaskForce config/supervisor.hpp "kForceLimit = 10.0;"
                       "kForceLimit = 4.0;" "supervisor: the force limit lies above")
softmpc_config_rejects(ContactLostAboveContact config/supervisor.hpp
                       "kContactLostForce = 0.1;" "kContactLostForce = 0.5;"
                       "supervisor: 0 < contact-lost force < contact force")
softmpc_config_rejects(SettleToleranceBeyondContact config/supervisor.hpp
                       "kSettleTolerance = 0.3;" "kSettleTolerance = 3.0;"
                       "supervisor: settle tolerance positive")
softmpc_config_rejects(SettleHoldBeyondTheTimeout config/supervisor.hpp "kSettleHoldTime = 0.2;"
                       "kSettleHoldTime = 9.0;" "supervisor: hold and grace times")
softmpc_config_rejects(ZeroRetractTimeout config/supervisor.hpp "kRetractTimeout = 10.0;"
                       "kRetractTimeout = 0.0;" "supervisor: timeouts positive")
softmpc_config_rejects(ApproachTimeoutShorterThanTheWorkspace config/supervisor.hpp
                       "kApproachTimeout = 30.0;" "kApproachTimeout = 10.0;"
                       "supervisor: the approach timeout covers")
softmpc_config_rejects(PlanAgeBelowASolvePeriod config/supervisor.hpp "kMaxPlanAge = 0.1;"
                       "kMaxPlanAge = 0.01;" "supervisor: plan age and heartbeat bounds")
softmpc_config_rejects(StartPlanTimeoutPastTheSettle config/supervisor.hpp
                       "kStartPlanTimeout = 2.0;" "kStartPlanTimeout = 9.0;"
                       "supervisor: first-plan gap and timeout")
softmpc_config_rejects(CommandMarginOutsideTheJointFault config/control.hpp
                       "kCommandJointMargin = deg(3.0);" "kCommandJointMargin = deg(5.5);"
                       "control: the command's joint margin inside the supervisor's")
softmpc_config_rejects(WorkspaceBelowTheApproach config/supervisor.hpp "kMaxTipHeight = 0.35;"
                       "kMaxTipHeight = 0.005;" "supervisor: the approach point lies above")
softmpc_config_rejects(DescentNoDeeperThanTheApproach config/supervisor.hpp
                       "kMaxDescentDepth = 0.04;" "kMaxDescentDepth = 0.01;"
                       "supervisor: the descent may go deeper")
softmpc_config_rejects(ShallowWorkspaceFloor config/supervisor.hpp "kMinTipHeight = -0.025;"
                       "kMinTipHeight = -0.001;" "supervisor: the workspace floor lies below")
softmpc_config_rejects(WorkspaceSmallerThanThePaths config/supervisor.hpp
                       "kMaxPlaneOffset = 0.15;" "kMaxPlaneOffset = 0.08;"
                       "supervisor: the workspace holds the task's paths")
softmpc_config_rejects(NoJointLimitMargin config/supervisor.hpp
                       "kJointLimitMargin = deg(5.0);" "kJointLimitMargin = deg(0.0);"
                       "supervisor: joint-limit margin positive")
softmpc_config_rejects(ZeroTrackingErrorBound config/supervisor.hpp
                       "kMaxTrackingError = 0.02;" "kMaxTrackingError = 0.0;"
                       "supervisor: tracking error bound positive")
softmpc_config_rejects(PlanAgeBeyondTheHorizon config/supervisor.hpp
                       "kPlanAgeFraction = 1.0;" "kPlanAgeFraction = 1.5;"
                       "supervisor: plan age fraction in (0, 1]")

# firmware.hpp
softmpc_config_rejects(PlannerOutranksControl config/firmware.hpp "kPlannerPriority = 0;"
                       "kPlannerPriority = 80;" "firmware: the control thread outranks")
softmpc_config_rejects(NegativeControlCpu config/firmware.hpp "kControlCpu = 1;"
                       "kControlCpu = -1;" "firmware: CPUs")
softmpc_config_rejects(LoggerOnTheControlCpu config/firmware.hpp "kLoggerCpu = 0;"
                       "kLoggerCpu = 1;" "firmware: the control thread has its CPU to itself")
softmpc_config_rejects(LogRingNotAPowerOfTwo config/firmware.hpp
                       "kLogRingCapacity = std::size_t{1} << 13;"
                       "kLogRingCapacity = std::size_t{3} << 12;" "firmware: log ring a power")
softmpc_config_rejects(LoggerDrainsTooRarely config/firmware.hpp "kLoggerDrainPeriod = 0.01;"
                       "kLoggerDrainPeriod = 3.0;" "firmware: the logger drains well before")
softmpc_config_rejects(TinyLogCap config/firmware.hpp "kLogMaxBytes = std::size_t{2} << 30;"
                       "kLogMaxBytes = 4096;" "firmware: log cap of at least 1 MiB")
softmpc_config_rejects(ZeroSessionStartTimeout config/firmware.hpp
                       "kSessionStartTimeout = 30.0;" "kSessionStartTimeout = 0.0;"
                       "firmware: session start timeout")
softmpc_config_rejects(NoEndLinger config/firmware.hpp "kEndLinger = 0.2;" "kEndLinger = 0.0;"
                       "firmware: session start timeout, linger")
softmpc_config_rejects(SmallThreadStack config/firmware.hpp
                       "kThreadStackBytes = std::size_t{8} << 20;"
                       "kThreadStackBytes = std::size_t{8} << 10;" "firmware: thread stack")

# tools/to_benchmark.hpp
softmpc_config_rejects(NoHorizonProblems config/tools/to_benchmark.hpp "kProblemCount = 10;"
                       "kProblemCount = 0;" "to_benchmark: counts and tolerances positive")

# tools/ipopt.hpp
softmpc_config_rejects(IpoptPrintLevelBeyondTwelve config/tools/ipopt.hpp "kPrintLevel = 0;"
                       "kPrintLevel = 13;" "ipopt: tolerances and caps positive")

# tools/jitter.hpp
softmpc_config_rejects(NoJitterThreads config/tools/jitter.hpp "kThreads = 1;" "kThreads = 0;"
                       "jitter: period, duration, threads")
softmpc_config_rejects(JitterPriorityAboveFifo config/tools/jitter.hpp "kPriority = 80;"
                       "kPriority = 100;" "jitter: SCHED_FIFO priority in 1..99")
softmpc_config_rejects(JitterHistogramShorterThanAPeriod config/tools/jitter.hpp
                       "kHistogramBins = 10000;" "kHistogramBins = 100;"
                       "jitter: the histogram covers at least one period")
softmpc_config_rejects(SmallJitterStack config/tools/jitter.hpp "kStackBytes = 262144;"
                       "kStackBytes = 4096;" "jitter: stack of at least 64 KiB")

# tools/sim.hpp
softmpc_config_rejects(ToolPushAboveTheFlange config/tools/sim.hpp "kToolPushHeight = 0.1;"
                       "kToolPushHeight = 0.2;" "sim: the tool push's force non-negative")
softmpc_config_rejects(CoarsePlantStep config/tools/sim.hpp "kTimeStep = 0.001;"
                       "kTimeStep = 0.02;" "sim: step in (0, 10 ms]")
softmpc_config_rejects(InvertedRandomStartClearance config/tools/sim.hpp
                       "kRandomStartMaxClearance = 0.30;" "kRandomStartMaxClearance = 0.01;"
                       "sim: random start ranges")
softmpc_config_rejects(NoTruthDecimation config/tools/sim.hpp "kTruthEvery = 1;"
                       "kTruthEvery = 0;" "sim: start clearance, truth decimation")
softmpc_config_rejects(NegativePositionDamping config/tools/sim.hpp
                       "kPositionDamping{200, 200, 100, 100, 40, 15, 15}"
                       "kPositionDamping{200, 200, 100, 100, 40, 15, -15}"
                       "sim: joint gains non-negative")
softmpc_config_rejects(CompliantHoldStiffestAlongTheToolAxis config/tools/sim.hpp
                       "kCompliantHoldStiffness{2000.0, 2000.0, 1000.0}"
                       "kCompliantHoldStiffness{2000.0, 2000.0, 3000.0}"
                       "sim: the compliant hold non-negative, softest along the tool axis")
softmpc_config_rejects(NoBristleStiffness config/tools/sim.hpp "kBristleStiffness = 1e4;"
                       "kBristleStiffness = 0.0;" "sim: contact law parameters")
softmpc_config_rejects(NoPadStiffness config/tools/sim.hpp "kPadStiffness = 4e4;"
                       "kPadStiffness = 0.0;" "sim: pulse and pad servo")
softmpc_config_rejects(MujocoImpedanceAboveOne config/tools/sim.hpp
                       "kMujocoImpedanceMax = 0.035;" "kMujocoImpedanceMax = 1.5;"
                       "sim: MuJoCo contact impedance")
softmpc_config_rejects(MassScaleOutOfItsBounds config/tools/sim.hpp "kMassScale = 1.0;"
                       "kMassScale = 3.0;" "sim: mass mismatch in its bounds")
softmpc_config_rejects(JointFrictionTooSteepForTheStep config/tools/sim.hpp
                       "kJointFrictionSpeed = 0.02;" "kJointFrictionSpeed = 0.001;"
                       "sim: joint friction explicit-stable")
softmpc_config_rejects(NegativeFtDelay config/tools/sim.hpp "kFtDelayPeriods = 0;"
                       "kFtDelayPeriods = -1;" "sim: F/T mismatch")

# tools/sim_link.hpp
softmpc_config_rejects(ZeroCommandTimeout config/tools/sim_link.hpp "kCommandTimeout = 0.005;"
                       "kCommandTimeout = 0.0;" "sim_link: command timeout positive")
softmpc_config_rejects(QualityGoodBelowFair config/tools/sim_link.hpp "kQualityGood = 0.95;"
                       "kQualityGood = 0.5;" "sim_link: quality thresholds")
softmpc_config_rejects(NoCommandingEntryCount config/tools/sim_link.hpp
                       "kCommandingEntryCount = 10;" "kCommandingEntryCount = 0;"
                       "sim_link: commanding entry count")
softmpc_config_rejects(SendHistoryNotAPowerOfTwo config/tools/sim_link.hpp
                       "kSendHistory = 128;" "kSendHistory = 100;"
                       "sim_link: send history a power of two")
softmpc_config_rejects(MalformedClientAddress config/tools/sim_link.hpp
                       "kClientAddress[] = \"127.0.0.1\";" "kClientAddress[] = \"127.0.0\";"
                       "sim_link: addresses must be dotted quads")
softmpc_config_rejects(ClientPortBeyond65535 config/tools/sim_link.hpp "kClientPort = 30200;"
                       "kClientPort = 70000;" "sim_link: ports in 1..65535")
softmpc_config_rejects(RdtRateBeyondAti config/tools/sim_link.hpp "kRdtRate = 1000.0;"
                       "kRdtRate = 8000.0;" "sim_link: RDT rate in (0, 7000] Hz")
softmpc_config_rejects(NegativeTorqueNoise config/tools/sim_link.hpp
                       "kTorqueNoiseSigma = 0.0005;" "kTorqueNoiseSigma = -0.0005;"
                       "sim_link: noise sigma >= 0")
softmpc_config_rejects(FaultQueueOfOne config/tools/sim_link.hpp "kFaultMaxHeld = 32;"
                       "kFaultMaxHeld = 1;" "sim_link: fault queue, drain, lockstep timeout")
softmpc_config_rejects(LockstepPollSliceOfZero config/tools/sim_link.hpp
                       "kLockstepPollSlice = 0.005;" "kLockstepPollSlice = 0.0;"
                       "sim_link: lockstep poll slice positive")

# tools/sysid.hpp
softmpc_config_rejects(TooFewSysidSamples config/tools/sysid.hpp "kMinSamples = 20;"
                       "kMinSamples = 2;" "sysid: data")
softmpc_config_rejects(ZeroConfidenceQuantile config/tools/sysid.hpp "kConfidenceZ = 1.959964;"
                       "kConfidenceZ = 0.0;" "sysid: fits")

# Every static_assert of config/ has a mutation above (by its message).
add_test(NAME ConfigHeader.EveryCheckHasAMutation
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/config/coverage_test.py
                 ${PROJECT_SOURCE_DIR} ${softmpc_config_expects_file})
