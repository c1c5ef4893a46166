#pragma once
// The control loop's state estimate, pure (times passed in, no heap, no exceptions):
// - JointEstimator: joint velocity from the measured positions, a backward difference through a
//   first-order low-pass; a step no joint can make in the elapsed time (factor x its speed
//   limit) is refused as a corrupted measurement, unless it persists.
// - ForceEstimator: the world contact force on the tool from the F/T sensor: the tool's weight
//   and the sensor's offset removed (the offset from a tare in free air), low-passed.
//
// The low-passes are the exact discretisation of 1 / (1 + s / (2 pi fc)) with the input held
// over each interval: y += alpha (u - y), alpha = 1 - exp(-2 pi fc dt) from the actual dt of
// each sample, so a late or early packet is weighted by the time it covers.

#include <cstdint>
#include <limits>

#include "config/config.hpp"
#include "config/control.hpp"
#include "firmware/control/low_pass.hpp"
#include "planner/model/types.hpp"

namespace firmware::control {

using planner::model::Mat3;
using planner::model::Vec3;
using planner::model::VecQ;

enum class JointEstimateStatus : std::uint8_t {
  kOk,
  kReset,      ///< first sample, time not increasing or a gap: q taken, velocity set to 0
  kNonFinite,  ///< q held NaN or Inf: rejected, the previous estimate kept
  /// A step beyond max_step_factor x qd_max x dt on some joint: rejected, the previous kept (its
  /// time too, so the next step is judged over the whole interval); max_rejects in a row: the
  /// arm is there, taken as a reset.
  kImplausible,
};

[[nodiscard]] constexpr const char* toString(JointEstimateStatus status) noexcept {
  switch (status) {
    case JointEstimateStatus::kOk:
      return "ok";
    case JointEstimateStatus::kReset:
      return "reset";
    case JointEstimateStatus::kNonFinite:
      return "non-finite";
    case JointEstimateStatus::kImplausible:
      return "implausible";
  }
  return "unknown";
}

class JointEstimator {
 public:
  /// From config::control (kVelocityCutoff, kMaxGap, kJointStep*) with the joints' speed limits
  /// qd_max [rad/s] (the model's: RobotModel::qd_max).
  explicit JointEstimator(const VecQ& qd_max) noexcept;
  /// cutoff_hz [Hz] of the velocity low-pass; max_gap_s [s] beyond which a sample resets; no
  /// step check.
  JointEstimator(double cutoff_hz, double max_gap_s) noexcept;
  /// ... and the step check: qd_max [rad/s] per joint, max_step_factor [-], max_rejects [-].
  JointEstimator(double cutoff_hz, double max_gap_s, const VecQ& qd_max, double max_step_factor,
                 int max_rejects) noexcept;

  /// Takes the measured q [rad] of a packet at t_ns [ns].
  [[nodiscard]] JointEstimateStatus update(std::int64_t t_ns, const VecQ& q) noexcept;
  /// Forgets the history: the next sample resets.
  void reset() noexcept { valid_ = false; }

  [[nodiscard]] bool valid() const noexcept { return valid_; }   ///< a finite sample was taken
  [[nodiscard]] const VecQ& q() const noexcept { return q_; }    ///< [rad] last measured
  [[nodiscard]] const VecQ& qd() const noexcept { return qd_; }  ///< [rad/s] filtered
  [[nodiscard]] std::int64_t timeNs() const noexcept { return t_ns_; }  ///< [ns] of q()

 private:
  double cutoff_hz_;
  std::int64_t max_gap_ns_;
  VecQ max_step_speed_ = VecQ::Constant(std::numeric_limits<double>::infinity());  // [rad/s]
  int max_rejects_ = 1;
  int rejects_ = 0;  // implausible samples in a row
  bool valid_ = false;
  std::int64_t t_ns_ = 0;
  VecQ q_ = VecQ::Zero();
  VecQ qd_ = VecQ::Zero();
};

enum class ForceEstimateStatus : std::uint8_t {
  kOk,
  kReset,      ///< first sample after the tare, time not increasing or a gap: filter restarted
  kNotTared,   ///< no tare yet: no force estimate (force() is zero)
  kTaring,     ///< the tare is averaging: no force estimate (force() is zero)
  kNonFinite,  ///< the sample held NaN or Inf: rejected, the previous estimate kept
};

[[nodiscard]] constexpr const char* toString(ForceEstimateStatus status) noexcept {
  switch (status) {
    case ForceEstimateStatus::kOk:
      return "ok";
    case ForceEstimateStatus::kReset:
      return "reset";
    case ForceEstimateStatus::kNotTared:
      return "not tared";
    case ForceEstimateStatus::kTaring:
      return "taring";
    case ForceEstimateStatus::kNonFinite:
      return "non-finite";
  }
  return "unknown";
}

/// The tare's own check (config::link::kFtTareMaxResidual, kFtTareMaxOffset): a tare that fails
/// it leaves the estimator untared, which the firmware reports as a refusal to start.
enum class TareCheck : std::uint8_t {
  kNotDone,           ///< no tare completed yet
  kPassed,            ///< the tare holds: tared()
  kResidualTooLarge,  ///< its readings spread beyond the bound (a touching or moving tool)
  kOffsetTooLarge,    ///< the offset is implausibly large (a loaded sensor, a wrong tool mass)
};

[[nodiscard]] constexpr const char* toString(TareCheck check) noexcept {
  switch (check) {
    case TareCheck::kNotDone:
      return "not done";
    case TareCheck::kPassed:
      return "passed";
    case TareCheck::kResidualTooLarge:
      return "free-air residual too large";
    case TareCheck::kOffsetTooLarge:
      return "offset too large";
  }
  return "unknown";
}

/// The sensor reads, in its frame, the load the tool puts on it: R_s f_s = m_tool g + F with
/// F the contact force on the tool (world) and R_s the sensor frame in world (the flange's, from
/// the forward kinematics of the arm). A reading also carries the sensor's offset o_s (its
/// frame), so F = R_s (f_s - o_s) - m_tool g. The tare estimates o_s as the mean of
/// f_s - R_s^T m_tool g over tare_samples readings in free air with the arm still.
class ForceEstimator {
 public:
  /// From config: tool mass, gravity, contact normal, kForceCutoff, kTareSamples, kMaxGap.
  ForceEstimator() noexcept;
  /// tool_mass [kg] below the sensor, gravity [m/s^2] world, normal n (unit, world) of F_n,
  /// cutoff_hz [Hz], tare_samples [-] >= 1, max_gap_s [s].
  /// max_tare_residual [N] and max_tare_offset [N] bound the tare (TareCheck; none by default).
  ForceEstimator(double tool_mass, const Vec3& gravity, const Vec3& normal, double cutoff_hz,
                 int tare_samples, double max_gap_s,
                 double max_tare_residual = std::numeric_limits<double>::infinity(),
                 double max_tare_offset = std::numeric_limits<double>::infinity()) noexcept;

  /// Starts (or restarts) a tare: the next tare_samples finite readings are averaged into the
  /// offset; no estimate until it completes.
  void startTare() noexcept;
  /// Takes one F/T reading: f_s [N] in the sensor frame, R_s the sensor frame in world, at t_ns
  /// [ns] (call once per new reading).
  [[nodiscard]] ForceEstimateStatus update(std::int64_t t_ns, const Vec3& f_s,
                                           const Mat3& R_s) noexcept;
  /// Sets the surface normal of normalForce() (unit, world; e.g. a tilted pad).
  void setNormal(const Vec3& normal) noexcept { n_ = normal; }

  [[nodiscard]] bool tared() const noexcept { return tared_; }
  /// The last completed tare against its bounds.
  [[nodiscard]] TareCheck tareCheck() const noexcept { return tare_check_; }
  /// [N] RMS of the last tare's readings about its offset: the free-air force once tared.
  [[nodiscard]] double tareResidual() const noexcept { return tare_residual_; }
  [[nodiscard]] bool taring() const noexcept { return taring_; }
  [[nodiscard]] const Vec3& offset() const noexcept { return offset_; }  ///< [N] o_s
  /// [N] filtered world contact force on the tool (zero until tared).
  [[nodiscard]] const Vec3& force() const noexcept { return force_.value(); }
  /// [N] unfiltered world contact force of the last reading (zero until tared).
  [[nodiscard]] const Vec3& rawForce() const noexcept { return raw_; }
  /// [N] F_n = n . F of the filtered force: positive when the surface pushes on the tool.
  [[nodiscard]] double normalForce() const noexcept { return n_.dot(force_.value()); }

 private:
  Vec3 weight_;  // [N] m_tool g, world
  Vec3 n_;
  int tare_samples_;

  bool tared_ = false;
  bool taring_ = false;
  double max_tare_residual_;
  double max_tare_offset_;
  int tare_count_ = 0;
  Vec3 tare_sum_ = Vec3::Zero();  // [N] sum of f_s - R_s^T m g
  double tare_square_sum_ = 0.0;  // [N^2] sum of |f_s - R_s^T m g|^2
  TareCheck tare_check_ = TareCheck::kNotDone;
  double tare_residual_ = 0.0;
  Vec3 offset_ = Vec3::Zero();

  Vec3 raw_ = Vec3::Zero();
  TimedLowPass<Vec3> force_;
};

}  // namespace firmware::control
