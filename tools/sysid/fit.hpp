#pragma once
// Identification of the pad from contact data (paper section VI-B, MODEL.md "System
// identification"): Young's modulus E from indentation by non-linear least squares on the Hertz
// law, and the friction coefficient mu and the viscous term k_d from sliding by robust (Huber)
// least squares on the paper's friction law. Pure functions of the samples; SI units. Each fit
// reports its estimates with 95 % confidence half-widths and R^2, or a status saying why not.

#include <cstdint>
#include <span>

namespace sysid {

enum class FitStatus : std::uint8_t {
  kOk,
  kNoContact,  ///< fewer than config::sysid::kMinSamples usable samples (no contact / sliding)
  kNonFinite,  ///< a sample or a parameter is NaN or infinite
  kBadModel,   ///< tip radius, Poisson ratio or modulus out of range
  kDiverged,   ///< the iteration hit its cap without meeting its tolerance
};

[[nodiscard]] const char* toString(FitStatus status) noexcept;

/// One indentation sample: how far the tip centre is below the height at which contact was
/// detected [m] (the fit adds its own offset to it, see fitHertz) and the normal force [N].
struct IndentationSample {
  double depth = 0.0;
  double force = 0.0;
};

/// One sliding sample: normal force [N], tangential speed of the contact point [m/s] and the
/// friction force against it [N].
struct SlidingSample {
  double normal_force = 0.0;
  double speed = 0.0;
  double friction = 0.0;
};

/// The samples the fits use: in contact (force >= config::sysid::kContactForce; the rigid-mount
/// fit also needs depth > 0), and for friction also sliding (>= config::sysid::kMinSlidingSpeed).
[[nodiscard]] bool inContact(const IndentationSample& s) noexcept;
[[nodiscard]] bool inSlidingContact(const SlidingSample& s) noexcept;

/// An estimate and the half-width of its 95 % confidence interval.
struct Estimate {
  double value = 0.0;
  double half_width = 0.0;
};

struct HertzFit {
  FitStatus status = FitStatus::kNoContact;
  Estimate young_modulus;  ///< E [Pa]
  /// [m] true indentation = depth + offset: where the pad surface really was relative to the
  /// detected first contact (the detection triggers after some indentation, so offset > 0).
  Estimate offset;
  /// [m/N] the mount's compliance in series with the pad (fitHertz only; 0 in the rigid fit):
  /// the pad's support and the arm yield a little under the force, and the tip travels that
  /// much further than the indentation.
  Estimate compliance;
  double r_squared = 0.0;  ///< fitHertz: of the depth; fitHertzRigidMount: of the force
  double rms = 0.0;        ///< residual root mean square: [m] fitHertz, [N] the rigid fit
  int samples = 0;         ///< in contact (force >= config::sysid::kContactForce), used
  int iterations = 0;
};

/// Fits depth = (9 F^2 / (16 E*^2 R))^(1/3) + compliance F - offset, E* = E / (1 - nu^2): the
/// Hertz law in its inverse form with the mount's series compliance, which is linear in
/// (offset, E*^(-2/3), compliance) and so solved in closed form (least squares by QR).
[[nodiscard]] HertzFit fitHertz(std::span<const IndentationSample> samples, double tip_radius,
                                double nu) noexcept;

/// The depth below the detected contact height [m] that fitHertz's model predicts for a normal
/// force F >= 0 [N]: the law above with the fit's E, offset and compliance (the rigid fit's
/// compliance is 0, so its F = 4/3 E* sqrt(R) (depth + offset)^(3/2) inverted). What fitHertz
/// minimises is the measured depth less this.
[[nodiscard]] double hertzDepth(const HertzFit& fit, double force, double tip_radius,
                                double nu) noexcept;

/// Fits F = 4/3 E* sqrt(R) (depth + offset)^(3/2) (a rigid mount) by Levenberg-Marquardt on
/// (E, offset) from the closed-form E at offset 0. The independent estimator of the tests; on
/// a compliant mount it reads the mount's travel as indentation and underestimates E.
[[nodiscard]] HertzFit fitHertzRigidMount(std::span<const IndentationSample> samples,
                                          double tip_radius, double nu) noexcept;

struct FrictionFit {
  FitStatus status = FitStatus::kNoContact;
  Estimate mu;             ///< [-]
  Estimate k_d;            ///< [N s/m]
  double r_squared = 0.0;  ///< of the friction force, unweighted, on the samples used
  double rms = 0.0;        ///< [N] unweighted residual root mean square
  double scale = 0.0;      ///< [N] robust residual scale (1.4826 x median absolute residual)
  int samples = 0;         ///< in contact and sliding (>= config::sysid::kMinSlidingSpeed), used
  int downweighted = 0;    ///< of those, beyond Huber's threshold at the end (outliers)
  int iterations = 0;
};

/// Fits F_f = mu F_n [1 + (2 nu - 1) 3 a^2 / (10 R^2)] + k_d v, a from F_n by the Hertz law
/// with modulus E, by iteratively reweighted least squares with Huber's weights.
[[nodiscard]] FrictionFit fitFriction(std::span<const SlidingSample> samples, double tip_radius,
                                      double nu, double young_modulus);

/// The friction force [N] that fitFriction's law, with the fit's mu and k_d, predicts at the
/// sample's normal force and speed (its measured friction unused). tip_radius, nu and
/// young_modulus: those the fit was given.
[[nodiscard]] double frictionForce(const FrictionFit& fit, const SlidingSample& s,
                                   double tip_radius, double nu, double young_modulus) noexcept;

/// The sample's Huber weight at the end of fitFriction's iteration, in (0, 1] (< 1: beyond the
/// threshold, counted in FrictionFit::downweighted), from the fit's mu, k_d and scale; 0 for a
/// sample the fit leaves out (not in sliding contact).
[[nodiscard]] double huberWeight(const FrictionFit& fit, const SlidingSample& s, double tip_radius,
                                 double nu, double young_modulus) noexcept;

}  // namespace sysid
