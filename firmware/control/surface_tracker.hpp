#pragma once
// Where the surface is, pure (times passed in, no heap, no exceptions): the surface's
// displacement s along its normal n from the configured plane, with its velocity and
// acceleration, for a pad that moves (the paper's pulsing platform).
//
// Measurement: in contact the surface is where the contact point is plus the Hertz indentation
// of the measured normal force, z = n . (p_c - p_0) + d(F_n); a tool pressed deeper moves p_c
// down and d up by as much, so z does not depend on how the tool moves, only on the surface
// (and on the contact model's E*, R).
//
// Observer: a constant-acceleration model (s, v, a) with a triple pole at -w
// (w = 2 pi bandwidth), ds = v + 3w r, dv = a + 3w^2 r, da = w^3 r with r = z - s, stepped by
// Euler at each sample's actual dt. Its error transfer is p^3 / (p + w)^3: a slow motion is
// followed with no lag (a 1 Hz sine at w = 2 pi 8 Hz to 0.2 % of its amplitude), the noise is
// cut above w.
//
// Below min_force there is no measurement (the Hertz inversion is too sensitive there): the
// estimate coasts at its velocity (acceleration dropped, speed clamped, for at most
// max_coast_s, then it stops). Below lost_force the tool is off the pad, and the estimate is
// also kept at most at the tip's height, since a surface the tool does not touch is below it. A
// tool that lost contact because the pad fell away is thus led after it instead of waiting where
// the contact was.
//
// Start: the estimate starts at the first measurement with the velocity of a line fitted to the
// surface heights read since the force first rose past lost_force in this touch (the light
// touch before min_force, where a single height is too sensitive to trust but a slope over a
// few of them is not). Started at rest instead, on a pad rising at 45 mm/s (5 mm at 1.5 Hz), the
// triple pole caught up late and overshot the crest by 0.6 mm, and the reference after it
// lifted the tool off.
//
// Innovation gate: a measurement further than innovation_gate from the prediction is not one
// (the pad cannot move that far in a sample; an F/T spike of the arm's own acceleration with the
// tool lifted reads as a contact at the tip's height): it is counted and the estimate coasts.
// Measured on a loaded machine without it: such spikes led the estimate up at its speed clamp
// and the reference after it, 30 mm off the pad. Only if every fresh sample disagrees for longer
// than gate_hold_s (the surface did move: a pad raised, a stiffness step) does the estimate
// restart from them, counted too.

#include <cstdint>

#include "config/control.hpp"

namespace firmware::control {

/// Parameters of the observer (config::control by default).
struct SurfaceTrackerParams {
  double bandwidth_hz = config::control::kSurfaceBandwidth;  ///< [Hz]
  double min_force = config::control::kSurfaceMinForce;      ///< [N] measured from this on
  double lost_force = config::control::kSurfaceLostForce;    ///< [N] off the pad below this
  double max_speed = config::control::kSurfaceMaxSpeed;      ///< [m/s] of the coasting estimate
  double max_coast_s = config::control::kSurfaceMaxCoast;    ///< [s] coasting, then it stops
  double max_gap_s = config::control::kMaxGap;               ///< [s] a longer gap restarts
  double innovation_gate = config::control::kSurfaceInnovationGate;  ///< [m] |z - s| accepted
  double gate_hold_s = config::control::kSurfaceGateHold;        ///< [s] gated this long: restart
  double min_start_span_s = config::control::kSurfaceStartSpan;  ///< [s] of touch for a slope
  double E_star = 0.0;  ///< [Pa] effective modulus of the contact model (> 0)
  double R = 0.0;       ///< [m] tip radius of the contact model (> 0)
};

enum class SurfaceStatus : std::uint8_t {
  kNone,       ///< no measurement yet: no estimate (valid() false)
  kTracking,   ///< in contact: corrected by the measurement
  kCoasting,   ///< out of contact (or no new force sample): predicted only
  kStarted,    ///< first measurement (or the first after a gap): the estimate set to it
  kNonFinite,  ///< a non-finite input: ignored, the estimate kept
  kGated,      ///< a measurement too far from the prediction: ignored (counted), predicted only
};

[[nodiscard]] constexpr const char* toString(SurfaceStatus status) noexcept {
  switch (status) {
    case SurfaceStatus::kNone:
      return "none";
    case SurfaceStatus::kTracking:
      return "tracking";
    case SurfaceStatus::kCoasting:
      return "coasting";
    case SurfaceStatus::kStarted:
      return "started";
    case SurfaceStatus::kNonFinite:
      return "non-finite";
    case SurfaceStatus::kGated:
      return "gated";
  }
  return "unknown";
}

class SurfaceTracker {
 public:
  explicit SurfaceTracker(const SurfaceTrackerParams& params) noexcept;

  /// One control cycle at t_ns [ns]: tip_height [m] = n . (p_c - p_0) of the measured contact
  /// point; normal_force [N] the raw measured F_n, used only if force_fresh (a new F/T sample
  /// this cycle).
  SurfaceStatus update(std::int64_t t_ns, double tip_height, double normal_force,
                       bool force_fresh) noexcept;
  /// Forgets the estimate: the next measurement starts it again.
  void reset() noexcept;

  [[nodiscard]] bool valid() const noexcept { return valid_; }
  [[nodiscard]] bool inContact() const noexcept { return in_contact_; }
  [[nodiscard]] double offset() const noexcept { return s_; }        ///< [m] s
  [[nodiscard]] double velocity() const noexcept { return v_; }      ///< [m/s]
  [[nodiscard]] double acceleration() const noexcept { return a_; }  ///< [m/s^2]
  /// Inputs ignored for being NaN or Inf (counted, never silently).
  [[nodiscard]] std::uint64_t nonFiniteInputs() const noexcept { return non_finite_; }
  /// Measurements the innovation gate refused, and the restarts after gate_hold_s of them.
  [[nodiscard]] std::uint64_t gatedMeasurements() const noexcept { return gated_; }
  [[nodiscard]] std::uint64_t gateRestarts() const noexcept { return gate_restarts_; }
  [[nodiscard]] const SurfaceTrackerParams& params() const noexcept { return params_; }

 private:
  void start(std::int64_t t_ns, double z, double v) noexcept;
  /// The light touch's line fit (see Start): a sample, its slope [m/s] (0 if under two samples
  /// or under min_start_span_s), and forgetting it.
  void addTouch(std::int64_t t_ns, double z) noexcept;
  [[nodiscard]] double touchSlope() const noexcept;
  void clearTouch() noexcept;

  SurfaceTrackerParams params_;
  double w_;  // [rad/s]
  std::int64_t max_gap_ns_;
  std::int64_t max_coast_ns_;
  std::int64_t gate_hold_ns_;
  std::int64_t gated_since_ns_ = -1;  // [ns] the first of the current run of gated samples
  std::int64_t contact_ns_ = 0;       // [ns] the last in-contact sample
  bool valid_ = false;
  bool in_contact_ = false;  // measured (F_n >= min_force)
  bool off_pad_ = false;     // F_n < lost_force
  std::int64_t t_ns_ = 0;
  double s_ = 0.0;
  double v_ = 0.0;
  double a_ = 0.0;
  // The light touch's sums for the line fit, times [s] from its first sample.
  std::int64_t touch_t0_ns_ = 0;
  int touch_n_ = 0;
  double touch_st_ = 0.0, touch_sz_ = 0.0, touch_stt_ = 0.0, touch_stz_ = 0.0, touch_span_ = 0.0;
  std::uint64_t non_finite_ = 0;
  std::uint64_t gated_ = 0;
  std::uint64_t gate_restarts_ = 0;
};

}  // namespace firmware::control
