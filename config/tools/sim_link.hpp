#pragma once
// sim_link: the simulator's side of the links (tools/kuka_sim: the KUKA controller's FRI side,
// the ATI box's RDT side, fault injection, clocks): periods [ms], timeouts [s], quality
// fractions [-], loopback addresses and ports, the F/T noise [N], [N m]. KUKA publishes no
// quality thresholds, so these are the simulator's own choices (see
// tools/kuka_sim/fri_robot_side.hpp). A tool's settings: the firmware never includes this.

#include "config/link.hpp"

namespace config::sim_link {

/// [ms] FRI sendPeriod and [-] receiveMultiplier (the client answers every M periods): the
/// controller's as the Sunrise application sets them (config::link).
inline constexpr int kSendPeriodMs = link::kFriSendPeriodMs;
inline constexpr int kReceiveMultiplier = link::kFriReceiveMultiplier;
/// [s] commanding with no valid command for this long ends commanding and holds the arm
/// (KUKA's torque example: a command at least every 5 ms).
inline constexpr double kCommandTimeout = 0.005;
/// [-] periods over which the client's timeliness is graded (../shared/WIRE.md: the last 100).
inline constexpr int kQualityWindow = 100;
/// [-] fractions of on-time periods in the window for each quality grade (below FAIR: POOR).
inline constexpr double kQualityExcellent = 0.99;
inline constexpr double kQualityGood = 0.95;
inline constexpr double kQualityFair = 0.80;
/// [-] consecutive valid, on-time commands that move COMMANDING_WAIT to COMMANDING_ACTIVE.
inline constexpr int kCommandingEntryCount = 10;
/// [-] monitoring messages whose send times are kept to match reflected counters (a power of
/// two; an answer reflecting an older message is stale).
inline constexpr int kSendHistory = 128;
/// The simulated robot's FRI endpoint (loopback) and the client it talks to.
inline constexpr char kRobotBindAddress[] = "127.0.0.1";
inline constexpr int kRobotPort = 30201;  ///< not 30200: the client binds that on loopback
inline constexpr char kClientAddress[] = "127.0.0.1";
inline constexpr int kClientPort = 30200;
/// The simulated Net F/T box's endpoint.
inline constexpr char kSensorBindAddress[] = "127.0.0.1";
inline constexpr int kSensorPort = 49152;
inline constexpr double kRdtRate = 1000.0;  ///< [Hz] record rate (ATI: up to 7000)
/// [N], [N m] Gaussian noise sigma of each force / torque axis (a mini45 reads about 0.02 N).
inline constexpr double kForceNoiseSigma = 0.02;
inline constexpr double kTorqueNoiseSigma = 0.0005;
inline constexpr unsigned long long kNoiseSeed = 1;  ///< [-] sensor noise PRNG seed
inline constexpr unsigned long long kFaultSeed = 2;  ///< [-] fault injection PRNG seed
/// [-] the status word of the F/T records after kuka_sim --ft-status-at (--ft-status): bit 31,
/// a fault bit by config::link::kRdtStatusWarningMask (WIRE.md gives only "0 = healthy").
inline constexpr unsigned kFtFaultStatusWord = 0x80000000U;
/// [-] datagrams a fault filter can hold back at once (delay, reorder, duplicate).
inline constexpr int kFaultMaxHeld = 32;
/// [-] datagrams one receive pump drains at most (bounds what a flood costs a period).
inline constexpr int kMaxDrainPerPeriod = 64;
/// [s] lockstep: wall time the simulator waits for the answer before advancing anyway, so that
/// a silent client still sees simulated time pass (and the command timeout fires).
inline constexpr double kLockstepWallTimeout = 0.02;
/// [s] lockstep: the wait for an answer is cut into slices of at most this, so that a caller
/// who knows the client is gone (Simulator::clientGone) ends a long wait within a slice instead
/// of at its timeout (the drills wait 20 s for a slow client).
inline constexpr double kLockstepPollSlice = 0.005;

static_assert(kCommandTimeout > 0, "sim_link: command timeout positive");
static_assert(kQualityWindow >= 1 && kQualityFair > 0 && kQualityFair <= kQualityGood &&
                  kQualityGood <= kQualityExcellent && kQualityExcellent <= 1,
              "sim_link: quality thresholds 0 < fair <= good <= excellent <= 1");
static_assert(kCommandingEntryCount >= 1, "sim_link: commanding entry count >= 1");
static_assert(kSendHistory >= 2 && (kSendHistory & (kSendHistory - 1)) == 0,
              "sim_link: send history a power of two");
static_assert(link::dottedQuad(kRobotBindAddress) && link::dottedQuad(kClientAddress) &&
                  link::dottedQuad(kSensorBindAddress),
              "sim_link: addresses must be dotted quads");
static_assert(kRobotPort > 0 && kRobotPort <= 65535 && kClientPort > 0 && kClientPort <= 65535 &&
                  kSensorPort > 0 && kSensorPort <= 65535,
              "sim_link: ports in 1..65535");
static_assert(kRdtRate > 0 && kRdtRate <= 7000, "sim_link: RDT rate in (0, 7000] Hz");
static_assert(kForceNoiseSigma >= 0 && kTorqueNoiseSigma >= 0, "sim_link: noise sigma >= 0");
static_assert(kFaultMaxHeld >= 2 && kMaxDrainPerPeriod >= 1 && kLockstepWallTimeout > 0,
              "sim_link: fault queue, drain, lockstep timeout");
static_assert(kLockstepPollSlice > 0 && kLockstepPollSlice <= kLockstepWallTimeout,
              "sim_link: lockstep poll slice positive, within the lockstep timeout");

}  // namespace config::sim_link
