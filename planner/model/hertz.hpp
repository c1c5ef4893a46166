#pragma once
// Hertz contact of a rigid sphere (radius R) on a soft elastic half-space (E, nu): the exact,
// unsmoothed closed-form laws of the paper's section III and appendix A (Johnson, Contact
// Mechanics, sec. 4.2 and 3.4). Pure functions of scalars; SI units.

namespace planner::model::hertz {

/// Lumped modulus E* = E / (1 - nu^2) for a rigid tool on a soft surface [Pa].
double effectiveModulus(double E, double nu) noexcept;

/// Indentation d = (9 F^2 / (16 E*^2 R))^(1/3) [m] for a normal force F >= 0 [N]; 0 for F <= 0.
double indentation(double F, double E_star, double R) noexcept;

/// Inverse law F = 4/3 E* sqrt(R) d^(3/2) [N]; 0 for d <= 0.
double normalForce(double d, double E_star, double R) noexcept;

/// Contact radius a = sqrt(R d) [m]; 0 for d <= 0.
double contactRadius(double d, double R) noexcept;

/// Normal stiffness K(F) = dF/dd = (6 E*^2 R F)^(1/3) [N/m]; 0 for F <= 0.
double stiffness(double F, double E_star, double R) noexcept;

/// Mean contact pressure p_m = F / (pi a^2) [Pa]; 0 if a <= 0.
double meanPressure(double F, double a) noexcept;

/// Friction coefficient factor of the paper, 1 + (2 nu - 1) 3 a^2 / (10 R^2) [-].
double frictionFactor(double a, double R, double nu) noexcept;

/// Surface stresses inside the contact circle divided by p_m, at rho = r / a in [0, 1]
/// (appendix A, written as in Johnson eq. 3.41 with p_0 = 3/2 p_m; the paper's appendix swaps
/// the second terms of sigma_r and sigma_theta and drops the 3/2 exponent).
struct StressRatios {
  double sigma_z;      ///< normal
  double sigma_r;      ///< radial
  double sigma_theta;  ///< hoop
};
StressRatios surfaceStress(double rho, double nu) noexcept;

}  // namespace planner::model::hertz
