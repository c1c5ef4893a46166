#include "tools/kuka_sim/plant.hpp"

#include "firmware/setup/setup_error.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>

#include "config/task.hpp"

namespace kuka_sim {
namespace {

using firmware::setup::SetupError;
using firmware::setup::SetupFault;

constexpr double kTwoPi = 2.0 * config::kPi;
constexpr int kErrorLength = 1000;  // MuJoCo's XML error buffer [chars]
// Set-up checks of the model against config/robot.hpp and config/contact.hpp.
constexpr double kModelTolerance = 1e-9;  // [m], [kg]
// postureForTip: damped least squares.
constexpr int kIkIterations = 500;
constexpr double kIkDamping = 1e-8;     // [m^2]
constexpr double kIkTolerance = 1e-10;  // [m], [rad]
constexpr double kIkMaxStep = 0.2;      // [rad] per iteration, keeps the linearisation honest
// MuJoCo's contact: the truth calls a contact sticking while its friction stays this fraction
// below mu F_n (MuJoCo's soft friction creeps, it has no exact stick state).
constexpr double kStickFraction = 0.99;
constexpr int kCondimFriction = 3;  // normal + two sliding directions, no torsion or rolling

// Element names of the arm in the MJCF (joint i+1 driven by motor i+1).
constexpr std::array<const char*, kNq> kJointNames{"joint1", "joint2", "joint3", "joint4",
                                                   "joint5", "joint6", "joint7"};
constexpr std::array<const char*, kNq> kMotorNames{"m1", "m2", "m3", "m4", "m5", "m6", "m7"};

// MuJoCo stores per-element arrays flat: element `id` of `stride` values starts here.
template <class T>
T* block(T* base, int stride, int id) {
  return base + static_cast<std::ptrdiff_t>(stride) * id;
}

double dot(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void cross(const double* a, const double* b, double* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

double norm(const double* a) { return std::sqrt(dot(a, a)); }

int requireId(const mjModel* m, mjtObj type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw SetupError(SetupFault::kConfiguration, "kuka_sim model", "missing", name);
  return id;
}

void copyMat(const double* src, Mat3& dst) { std::copy(src, src + 9, dst.begin()); }

// MuJoCo's solimp impedance d at depth x (documented power-law sigmoid of x / width from dmin to
// dmax, inflection at the midpoint): the calibration needs it at the working depth.
double impedance(double depth, double width) {
  namespace cs = config::sim;
  const double x = std::clamp(depth / width, 0.0, 1.0);
  const double p = cs::kMujocoImpedancePower, mid = cs::kMujocoImpedanceMidpoint;
  const double y = x <= mid ? std::pow(x, p) / std::pow(mid, p - 1.0)
                            : 1.0 - std::pow(1.0 - x, p) / std::pow(1.0 - mid, p - 1.0);
  return cs::kMujocoImpedanceMin + y * (cs::kMujocoImpedanceMax - cs::kMujocoImpedanceMin);
}

double effectiveModulus(const SurfaceParams& s) {
  return s.young_modulus / (1.0 - s.poisson * s.poisson);
}

}  // namespace

const char* toString(ContactLaw law) noexcept {
  switch (law) {
    case ContactLaw::kHertz:
      return "hertz";
    case ContactLaw::kMujoco:
      return "mujoco";
  }
  return "unknown";
}

double SmoothMap::scale(double u, double v) const noexcept {
  double s = 1.0 + grad_u * u + grad_v * v;
  if (ripple != 0.0 && wavelength > 0.0) {
    s += ripple * std::sin(kTwoPi * u / wavelength) * std::sin(kTwoPi * v / wavelength);
  }
  return std::max(s, kMinScale);
}

Plant::Plant(const std::string& model_path, const SurfaceParams& surface, const SimOptions& options)
    : surface_(surface), options_(options) {
  char error[kErrorLength] = "";
  m_ = mj_loadXML(model_path.c_str(), nullptr, error, kErrorLength);
  if (m_ == nullptr)
    throw SetupError(SetupFault::kConfiguration, "kuka_sim model", error, model_path);
  nominal_ = m_;
  d_ = mj_makeData(m_);
  scratch_ = mj_makeData(m_);
  if (d_ == nullptr || scratch_ == nullptr) {
    mj_deleteData(d_);
    mj_deleteModel(m_);
    throw SetupError(SetupFault::kIo, "kuka_sim model", "mj_makeData failed", model_path);
  }
  try {
    if (std::abs(m_->opt.timestep - kDt) > kModelTolerance * kDt) {
      throw SetupError(SetupFault::kConfiguration, "kuka_sim model",
                       "timestep differs from config::sim::kTimeStep");
    }
    tool_body_ = requireId(m_, mjOBJ_BODY, "tool");
    pad_body_ = requireId(m_, mjOBJ_BODY, "platform");
    pad_geom_ = requireId(m_, mjOBJ_GEOM, "tissue");
    tip_site_ = requireId(m_, mjOBJ_SITE, "tipc");
    ft_site_ = requireId(m_, mjOBJ_SITE, "ft");
    pad_joint_ = requireId(m_, mjOBJ_JOINT, "lift");
    pad_actuator_ = requireId(m_, mjOBJ_ACTUATOR, "lift_motor");
    pad_qpos_ = m_->jnt_qposadr[pad_joint_];
    pad_dof_ = m_->jnt_dofadr[pad_joint_];
    tip_geom_ = requireId(m_, mjOBJ_GEOM, "tip");
    for (int i = 0; i < kNq; ++i) {
      const int j = requireId(m_, mjOBJ_JOINT, kJointNames[i]);
      arm_qpos_[i] = m_->jnt_qposadr[j];
      arm_dof_[i] = m_->jnt_dofadr[j];
      arm_body_[i] = m_->jnt_bodyid[j];
      arm_actuator_[i] = requireId(m_, mjOBJ_ACTUATOR, kMotorNames[i]);
    }
    const int force_sensor = requireId(m_, mjOBJ_SENSOR, "ft_force");
    const int torque_sensor = requireId(m_, mjOBJ_SENSOR, "ft_torque");
    ft_force_adr_ = m_->sensor_adr[force_sensor];
    ft_torque_adr_ = m_->sensor_adr[torque_sensor];

    // The model must be the robot of config/robot.hpp (the planner plans for that one).
    tip_radius_ = *block(m_->geom_size, 3, tip_geom_);
    const auto& tool = config::robot::kTool;
    if (std::abs(tip_radius_ - tool.tip_radius) > kModelTolerance ||
        std::abs(m_->body_mass[tool_body_] - tool.mass) > kModelTolerance) {
      throw SetupError(SetupFault::kConfiguration, "kuka_sim model",
                       "tool differs from config::robot::kTool");
    }
    pad_mass_ = m_->body_subtreemass[pad_body_] + m_->dof_armature[pad_dof_];

    // Tilt: rotate the pad about the centre of its top face (config::contact::kPoint).
    mj_forward(m_, d_);
    const double* n0 = block(d_->geom_xmat, 9, pad_geom_);  // columns: pad axes in world
    const double half = m_->geom_size[3 * pad_geom_ + 2];
    const double face[3] = {block(d_->geom_xpos, 3, pad_geom_)[0] + half * n0[2],
                            d_->geom_xpos[3 * pad_geom_ + 1] + half * n0[5],
                            d_->geom_xpos[3 * pad_geom_ + 2] + half * n0[8]};
    const auto& p_s = config::contact::kPoint;
    if (std::abs(face[0] - p_s.x) + std::abs(face[1] - p_s.y) + std::abs(face[2] - p_s.z) >
        kModelTolerance) {
      throw SetupError(SetupFault::kConfiguration, "kuka_sim model",
                       "pad top differs from config::contact::kPoint");
    }
    double n[3] = {surface_.normal[0], surface_.normal[1], surface_.normal[2]};
    const double n_len = norm(n);
    const double z[3] = {n0[2], n0[5], n0[8]};
    if (!(n_len > 0))
      throw SetupError(SetupFault::kConfiguration, "kuka_sim surface", "normal of zero length");
    for (double& c : n) c /= n_len;
    double axis[3];
    cross(z, n, axis);
    const double s = norm(axis), c = dot(z, n);
    if (c <= 0)
      throw SetupError(SetupFault::kConfiguration, "kuka_sim surface",
                       "tilted by 90 degrees or more");
    if (s > 0) {
      const double angle = std::atan2(s, c);
      const double q_tilt[4] = {std::cos(angle / 2), std::sin(angle / 2) * axis[0] / s,
                                std::sin(angle / 2) * axis[1] / s,
                                std::sin(angle / 2) * axis[2] / s};
      double* body_quat = block(m_->body_quat, 4, pad_body_);
      double* body_pos = block(m_->body_pos, 3, pad_body_);
      double rotated_quat[4];
      mju_mulQuat(rotated_quat, q_tilt, body_quat);
      mju_copy4(body_quat, rotated_quat);
      const double lever[3] = {body_pos[0] - face[0], body_pos[1] - face[1], body_pos[2] - face[2]};
      double rotated[3];
      mju_rotVecQuat(rotated, lever, q_tilt);
      for (int k = 0; k < 3; ++k) body_pos[k] = face[k] + rotated[k];
    }
    if (options_.mass_scale != 1.0 || options_.com_offset != 0.0) setUpMismatch();
    if (options_.contact == ContactLaw::kMujoco) setUpMujocoContact();
  } catch (...) {
    if (nominal_ != m_) mj_deleteModel(nominal_);
    mj_deleteData(scratch_);
    mj_deleteData(d_);
    mj_deleteModel(m_);
    throw;
  }
  g_.assign(static_cast<std::size_t>(m_->nv), 0.0);
  jac_.assign(6 * static_cast<std::size_t>(m_->nv), 0.0);
  step_qpos_.assign(static_cast<std::size_t>(m_->nq), 0.0);
  step_qvel_.assign(static_cast<std::size_t>(m_->nv), 0.0);
  inverse_.assign(static_cast<std::size_t>(m_->nv), 0.0);
  reset(JointVector{});
}

Plant::~Plant() {
  if (nominal_ != m_) mj_deleteModel(nominal_);
  mj_deleteData(scratch_);
  mj_deleteData(d_);
  mj_deleteModel(m_);
}

// The physics gets the mismatched links; the emulated controller's gravity compensation keeps
// the nominal model (a KUKA compensates with its own model, not with the true arm) unless told
// that its model is the true one.
void Plant::setUpMismatch() {
  if (!(options_.mass_scale > 0.0)) {
    throw SetupError(SetupFault::kConfiguration, "kuka_sim mismatch", "mass scale must be > 0");
  }
  if (!options_.compensate_true_gravity) {
    nominal_ = mj_copyModel(nullptr, m_);
    if (nominal_ == nullptr) {
      nominal_ = m_;
      throw SetupError(SetupFault::kIo, "kuka_sim mismatch", "mj_copyModel failed");
    }
  }
  for (const int body : arm_body_) {
    m_->body_mass[body] *= options_.mass_scale;
    for (int k = 0; k < 3; ++k) block(m_->body_inertia, 3, body)[k] *= options_.mass_scale;
    block(m_->body_ipos, 3, body)[0] += options_.com_offset;
  }
}

// MuJoCo's static contact force at depth x is s d(x)^2 x / (dmax^2 (1 - d(x)) A): its reference
// acceleration s d x / dmax^2 over its regulariser R = A (1 - d) / d, with A the pair's inverse
// weight (invweight0 of the two bodies, fixed at compile time). The solimp shape of config::sim
// makes that grow as x^1.5; s is chosen so that it equals the task force at the Hertz depth of
// the task force, and the damping so that dF/d(x') there is Hunt-Crossley's 3/2 alpha F.
void Plant::setUpMujocoContact() {
  namespace cs = config::sim;
  m_->opt.disableflags &= ~static_cast<int>(mjDSBL_CONTACT);
  m_->opt.cone = mjCONE_ELLIPTIC;
  m_->opt.impratio = cs::kMujocoImpRatio;
  MujocoContactCalibration& c = calibration_;
  c.reference_force = config::task::kNormalForce;
  c.modulus = effectiveModulus(surface_);
  c.reference_depth = std::cbrt(9.0 * c.reference_force * c.reference_force /
                                (16.0 * c.modulus * c.modulus * tip_radius_));
  const double width = cs::kMujocoImpedanceWidth * c.reference_depth;
  c.impedance = impedance(c.reference_depth, width);
  // invweight0 holds (translational, rotational) per body.
  c.inverse_weight =
      *block(m_->body_invweight0, 2, tool_body_) + *block(m_->body_invweight0, 2, pad_body_);
  const double d = c.impedance, d_max = cs::kMujocoImpedanceMax;
  c.stiffness = c.reference_force * d_max * d_max * (1.0 - d) * c.inverse_weight /
                (c.reference_depth * d * d);
  c.damping =
      1.5 * surface_.hunt_crossley * c.reference_force * d_max * (1.0 - d) * c.inverse_weight / d;
  const double solimp[mjNIMP] = {cs::kMujocoImpedanceMin, cs::kMujocoImpedanceMax, width,
                                 cs::kMujocoImpedanceMidpoint, cs::kMujocoImpedancePower};
  for (const int g : {tip_geom_, pad_geom_}) {
    m_->geom_contype[g] = 1;
    m_->geom_conaffinity[g] = 1;
    m_->geom_condim[g] = kCondimFriction;
    m_->geom_priority[g] = 0;
    m_->geom_solmix[g] = 1.0;
    m_->geom_margin[g] = 0.0;
    m_->geom_gap[g] = 0.0;
    std::copy(solimp, solimp + mjNIMP, block(m_->geom_solimp, mjNIMP, g));
  }
  setMujocoMaterial(0.0, 0.0);
}

// Stiffness and damping scale with the local E* (Hertz's force does at any depth), friction is
// the local mu. The collision of the next mj_step1 copies them into the contact: one step late.
void Plant::setMujocoMaterial(double u, double v) noexcept {
  const double scale =
      effectiveModulus(surface_) * surface_.stiffness_map.scale(u, v) / calibration_.modulus;
  const double mu = surface_.friction * surface_.friction_map.scale(u, v);
  for (const int g : {tip_geom_, pad_geom_}) {
    block(m_->geom_solref, mjNREF, g)[0] = -calibration_.stiffness * scale;
    block(m_->geom_solref, mjNREF, g)[1] = -calibration_.damping * scale;
    block(m_->geom_friction, 3, g)[0] = mu;
  }
}

void Plant::setSurface(const SurfaceParams& surface) noexcept {
  const Vec3 normal = surface_.normal;
  surface_ = surface;
  surface_.normal = normal;
}

void Plant::removePad() noexcept {
  pad_removed_ = true;
  bristle_ = {};
  // MuJoCo's law: the pair no longer collides.
  m_->geom_contype[pad_geom_] = 0;
  m_->geom_conaffinity[pad_geom_] = 0;
}

void Plant::setToolPush(const std::array<double, 3>& force, double height) noexcept {
  push_force_ = force;
  push_height_ = height;
}

void Plant::applyToolPush() noexcept {
  double* w = block(d_->xfrc_applied, 6, tool_body_);
  // MuJoCo's law leaves the tool's applied wrench to MuJoCo: nothing else writes it.
  if (options_.contact == ContactLaw::kMujoco) std::fill(w, w + 6, 0.0);
  const double* centre = block(d_->site_xpos, 3, tip_site_);
  const double* r = block(d_->site_xmat, 9, tip_site_);
  double lever[3];
  for (int k = 0; k < 3; ++k) {
    push_point_[k] = centre[k] - push_height_ * r[3 * k + 2];  // up the tool's z axis
    lever[k] = push_point_[k] - d_->xipos[3 * tool_body_ + k];
    w[k] += push_force_[k];
  }
  double moment[3];
  cross(lever, push_force_.data(), moment);
  for (int k = 0; k < 3; ++k) w[3 + k] += moment[k];
}

void Plant::reset(const JointVector& q0) {
  mj_resetData(m_, d_);
  for (int i = 0; i < kNq; ++i) d_->qpos[arm_qpos_[i]] = q0[i];
  bristle_ = {};
  holding_compliant_ = false;
  mj_forward(m_, d_);
  // Hold still (gravity only) so that the acceleration-stage sensors read a resting arm.
  computeGravity();
  for (int i = 0; i < kNq; ++i) d_->ctrl[arm_actuator_[i]] = g_[arm_dof_[i]];
  d_->ctrl[pad_actuator_] = g_[pad_dof_];
  out_ = PlantOutput{};
  applyContact();  // at rest the bristle stays relaxed; a tip placed in the pad is pushed
  mj_forward(m_, d_);
  saveStepStart();
  observe();
}

// G(q) is qfrc_bias at zero velocity. The live data's qfrc_bias also holds the Coriolis and
// centrifugal terms, and mj_rne on it would use its body velocities (cvel), so evaluate on a
// scratch copy of the positions with the velocities zeroed.
void Plant::computeGravity() noexcept {
  mju_copy(scratch_->qpos, d_->qpos, m_->nq);
  mju_zero(scratch_->qvel, m_->nv);
  mj_kinematics(nominal_, scratch_);
  mj_comPos(nominal_, scratch_);
  mj_comVel(nominal_, scratch_);
  mj_rne(nominal_, scratch_, 0, g_.data());
}

// Friction inside the joints (between motor and link): the joint torque sensors see it, the
// F/T sensor does not, hence qfrc_applied. Explicit at the start of the step.
void Plant::applyMismatch() noexcept {
  const double f_c = options_.joint_friction, c = options_.joint_viscous;
  for (int i = 0; i < kNq; ++i) {
    const double qd = d_->qvel[arm_dof_[i]];
    d_->qfrc_applied[arm_dof_[i]] =
        -f_c * std::tanh(qd / config::sim::kJointFrictionSpeed) - c * qd;
  }
}

// After mj_step1 the site's pose and the Jacobian are those of the state at t.
void Plant::compliantHoldTorque() noexcept {
  const double* x = block(d_->site_xpos, 3, tip_site_);
  const double* r = block(d_->site_xmat, 9, tip_site_);  // row-major, columns: tool axes
  if (!holding_compliant_) {
    holding_compliant_ = true;
    hold_steps_ = 0;
    std::copy(x, x + 3, hold_tip_.begin());
    copyMat(r, hold_rotation_);
  }
  // The set point backs off along the held tool axis (its rotation's third column).
  const double back = std::min(config::sim::kCompliantRetractDistance,
                               config::sim::kCompliantRetractSpeed * kDt * hold_steps_);
  ++hold_steps_;
  double target[3];
  for (int k = 0; k < 3; ++k) target[k] = hold_tip_[k] - back * hold_rotation_[3 * k + 2];
  const int nv = m_->nv;
  double* jp = jac_.data();
  double* jr = block(jac_.data(), 3, nv);
  mj_jacSite(m_, d_, jp, jr, tip_site_);
  double v[3] = {0, 0, 0}, w[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < kNq; ++i) {
      v[k] += jp[k * nv + arm_dof_[i]] * d_->qvel[arm_dof_[i]];
      w[k] += jr[k * nv + arm_dof_[i]] * d_->qvel[arm_dof_[i]];
    }
  }
  // Translation in the tool frame: f_tool = K (R^T (x_hold - x)) - D (R^T v), f = R f_tool.
  double f[3] = {0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    double e = 0.0, va = 0.0;
    for (int k = 0; k < 3; ++k) {
      e += r[3 * k + a] * (target[k] - x[k]);
      va += r[3 * k + a] * v[k];
    }
    const double fa =
        config::sim::kCompliantHoldStiffness[a] * e - config::sim::kCompliantHoldDamping[a] * va;
    for (int k = 0; k < 3; ++k) f[k] += r[3 * k + a] * fa;
  }
  // Rotation: the small-angle error 1/2 sum_a (r_a x r_hold_a) of the tool axes' columns.
  double m[3] = {0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    const double ra[3] = {r[a], r[3 + a], r[6 + a]};
    const double ha[3] = {hold_rotation_[a], hold_rotation_[3 + a], hold_rotation_[6 + a]};
    double c[3];
    cross(ra, ha, c);
    for (int k = 0; k < 3; ++k) m[k] += 0.5 * c[k];
  }
  for (int k = 0; k < 3; ++k) {
    m[k] = config::sim::kCompliantHoldRotStiffness * m[k] -
           config::sim::kCompliantHoldRotDamping * w[k];
  }
  for (int i = 0; i < kNq; ++i) {
    const int col = arm_dof_[i];
    hold_tau_[i] = 0.0;
    for (int k = 0; k < 3; ++k) hold_tau_[i] += jp[k * nv + col] * f[k] + jr[k * nv + col] * m[k];
  }
}

void Plant::actuate(const PlantCommand& command) noexcept {
  const bool torque_mode = command.mode == ControlMode::kTorque;
  const bool compliant = command.mode == ControlMode::kCompliantHold;
  if (compliant) {
    compliantHoldTorque();
  } else {
    holding_compliant_ = false;
  }
  const JointVector& k = torque_mode ? options_.joint_stiffness : options_.position_stiffness;
  const JointVector& c = compliant     ? config::sim::kCompliantHoldJointDamping
                         : torque_mode ? options_.joint_damping
                                       : options_.position_damping;
  out_.torque_limited = false;
  for (int i = 0; i < kNq; ++i) {
    const double q = d_->qpos[arm_qpos_[i]];
    const double qd = d_->qvel[arm_dof_[i]];
    double tau = g_[arm_dof_[i]] - c[i] * qd;
    if (compliant) {
      tau += hold_tau_[i];
    } else {
      tau += k[i] * (command.q_cmd[i] - q);
    }
    if (torque_mode) tau += command.tau_cmd[i];
    const double limit = config::robot::kLinks[i].tau_max;
    if (std::abs(tau) > limit) out_.torque_limited = true;
    tau = std::clamp(tau, -limit, limit);
    d_->ctrl[arm_actuator_[i]] = tau;
    out_.tau_applied[i] = tau;
    out_.tau_gravity[i] = g_[arm_dof_[i]];
  }
  // The pad's servo: reference offset + A sin(w t + phase), PD + gravity + acceleration
  // feed-forward.
  const double w = kTwoPi * surface_.pulse_frequency;
  const double wt = w * d_->time + surface_.pulse_phase;
  const double a = surface_.pulse_amplitude;
  const double z_ref = command.pad_offset + a * std::sin(wt);
  const double v_ref = a * w * std::cos(wt);
  const double acc_ref = -a * w * w * std::sin(wt);
  const double z = d_->qpos[pad_qpos_];
  const double zd = d_->qvel[pad_dof_];
  d_->ctrl[pad_actuator_] = pad_mass_ * acc_ref + g_[pad_dof_] +
                            options_.pad_stiffness * (z_ref - z) +
                            options_.pad_damping * (v_ref - zd);
}

// Sphere (tip) against the pad's top face, a plane bounded by the box's footprint: the
// distance is exact and cheap, so MuJoCo's collision is disabled in the model altogether.
void Plant::applyContact() noexcept {
  GroundTruth& tr = out_.truth;
  const double* rot = block(d_->geom_xmat, 9, pad_geom_);
  const double eu[3] = {rot[0], rot[3], rot[6]};
  const double ev[3] = {rot[1], rot[4], rot[7]};
  const double n[3] = {rot[2], rot[5], rot[8]};
  const double* size = block(m_->geom_size, 3, pad_geom_);
  const double* centre = block(d_->site_xpos, 3, tip_site_);
  double rel[3];  // tip centre relative to the centre of the top face
  for (int k = 0; k < 3; ++k)
    rel[k] = centre[k] - (d_->geom_xpos[3 * pad_geom_ + k] + size[2] * n[k]);
  const double u = dot(rel, eu), v = dot(rel, ev);
  const double R = tip_radius_;
  const double depth = R - dot(rel, n);

  double point[3], tip_vel[6], v_rel[3];
  for (int k = 0; k < 3; ++k) point[k] = centre[k] - R * n[k];
  mj_objectVelocity(m_, d_, mjOBJ_SITE, tip_site_, tip_vel, 0);  // [w; v] at the centre
  const double lever[3] = {-R * n[0], -R * n[1], -R * n[2]};
  double w_cross_r[3];
  cross(tip_vel, lever, w_cross_r);
  const double pad_speed = d_->qvel[pad_dof_];
  const double* pad_axis = block(d_->xaxis, 3, pad_joint_);
  for (int k = 0; k < 3; ++k) v_rel[k] = tip_vel[3 + k] + w_cross_r[k] - pad_speed * pad_axis[k];
  const double v_n = dot(v_rel, n);
  double v_t[3];
  for (int k = 0; k < 3; ++k) v_t[k] = v_rel[k] - v_n * n[k];
  // The contact's geometry for the truth record, whichever law makes the force.
  const auto recordGeometry = [&] {
    for (int k = 0; k < 3; ++k) {
      tr.contact_point[k] = point[k];
      tr.normal[k] = n[k];
      tr.tangential_velocity[k] = v_t[k];
      tr.tip_position[k] = centre[k];
      tr.tip_velocity[k] = tip_vel[3 + k];
    }
    copyMat(block(d_->site_xmat, 9, tip_site_), tr.tool_rotation);
  };

  if (options_.contact == ContactLaw::kMujoco) {
    // MuJoCo's solver makes the force (readMujocoContact); the truth keeps the geometry.
    tr.in_contact = !pad_removed_ && depth > 0 && std::abs(u) <= size[0] && std::abs(v) <= size[1];
    tr.indentation = std::max(depth, 0.0);
    tr.indentation_rate = -v_n;
    tr.local_modulus = surface_.young_modulus * surface_.stiffness_map.scale(u, v);
    tr.local_friction = surface_.friction * surface_.friction_map.scale(u, v);
    setMujocoMaterial(u, v);
    recordGeometry();
    return;
  }
  double force[3] = {0, 0, 0};
  tr.in_contact = !pad_removed_ && depth > 0 && std::abs(u) <= size[0] && std::abs(v) <= size[1];
  tr.indentation = std::max(depth, 0.0);
  tr.indentation_rate = -v_n;
  tr.sticking = false;
  tr.normal_force = tr.tangential_force = 0;
  tr.local_modulus = surface_.young_modulus * surface_.stiffness_map.scale(u, v);
  tr.local_friction = surface_.friction * surface_.friction_map.scale(u, v);
  if (tr.in_contact) {
    // Hertz, rigid sphere on an elastic half-space: F = 4/3 E* sqrt(R) d^3/2, E* = E/(1-nu^2);
    // Hunt-Crossley damping scales it by (1 + 3/2 alpha dd/dt), never pulling.
    const double nu = surface_.poisson;
    const double e_star = tr.local_modulus / (1.0 - nu * nu);
    const double elastic = 4.0 / 3.0 * e_star * std::sqrt(R) * depth * std::sqrt(depth);
    const double f_n =
        std::max(elastic * (1.0 + 1.5 * surface_.hunt_crossley * tr.indentation_rate), 0.0);
    // The paper's friction: mu F_n [1 + (2 nu - 1) 3 a^2 / (10 R^2)] + k_d v, a^2 = R d. The
    // Coulomb part is a bristle of stiffness k_b clamped at that slip force, so the tip sticks
    // below it; in steady sliding the bristle is saturated along v_t and the law is exact.
    const double a2 = R * depth;
    const double slip =
        tr.local_friction * f_n * (1.0 + (2.0 * nu - 1.0) * 3.0 * a2 / (10.0 * R * R));
    const double kb = surface_.bristle_stiffness;
    const double z_n = dot(bristle_.data(), n);  // the face may have turned: stay in-plane
    for (int k = 0; k < 3; ++k) bristle_[k] += v_t[k] * kDt - z_n * n[k];
    const double z_len = norm(bristle_.data());
    if (kb * z_len > slip) {
      const double shrink = slip / (kb * z_len);
      for (double& z : bristle_) z *= shrink;
    } else {
      tr.sticking = true;
    }
    double f_t[3];
    for (int k = 0; k < 3; ++k) {
      f_t[k] = -kb * bristle_[k] - surface_.viscous * v_t[k];
      force[k] = f_n * n[k] + f_t[k];
    }
    tr.normal_force = f_n;
    tr.tangential_force = norm(f_t);
  } else {
    bristle_ = {};
  }

  // Equal and opposite wrenches at the body centres of mass (xfrc_applied's point).
  double* tool_wrench = block(d_->xfrc_applied, 6, tool_body_);
  double* pad_wrench = block(d_->xfrc_applied, 6, pad_body_);
  double r_tool[3], r_pad[3];
  for (int k = 0; k < 3; ++k) {
    r_tool[k] = point[k] - d_->xipos[3 * tool_body_ + k];
    r_pad[k] = point[k] - d_->xipos[3 * pad_body_ + k];
    tool_wrench[k] = force[k];
    pad_wrench[k] = -force[k];
  }
  cross(r_tool, force, tool_wrench + 3);
  cross(r_pad, force, pad_wrench + 3);
  for (int k = 3; k < 6; ++k) pad_wrench[k] = -pad_wrench[k];

  for (int k = 0; k < 3; ++k) tr.contact_force[k] = force[k];
  recordGeometry();
}

// After mj_step2 the kinematics, the sensors and cfrc_int still describe the start of the
// step (the instant of the applied forces); qpos/qvel are already the end of the step.
// The contact force MuJoCo applied (efc_force of the tip/pad contact), on the tool, world frame.
// The contact frame's first row is the normal from geom1 to geom2, and the force acts on geom2.
void Plant::readMujocoContact() noexcept {
  GroundTruth& tr = out_.truth;
  double force[3] = {0, 0, 0};
  for (int i = 0; i < d_->ncon; ++i) {
    const mjContact& con = d_->contact[i];
    const bool tip_second = con.geom2 == tip_geom_ && con.geom1 == pad_geom_;
    const bool tip_first = con.geom1 == tip_geom_ && con.geom2 == pad_geom_;
    if ((!tip_first && !tip_second) || con.efc_address < 0) continue;
    double local[6];
    mj_contactForce(m_, d_, i, local);
    const double sign = tip_second ? 1.0 : -1.0;
    for (int k = 0; k < 3; ++k) {
      force[k] += sign * (local[0] * con.frame[k] + local[1] * con.frame[3 + k] +
                          local[2] * con.frame[6 + k]);
    }
  }
  const double f_n = dot(force, tr.normal.data());
  double f_t[3];
  for (int k = 0; k < 3; ++k) {
    f_t[k] = force[k] - f_n * tr.normal[k];
    tr.contact_force[k] = force[k];
  }
  tr.normal_force = std::max(f_n, 0.0);
  tr.tangential_force = norm(f_t);
  tr.sticking = tr.in_contact && tr.tangential_force < kStickFraction * tr.local_friction * f_n;
}

void Plant::saveStepStart() noexcept {
  mju_copy(step_qpos_.data(), d_->qpos, m_->nq);
  mju_copy(step_qvel_.data(), d_->qvel, m_->nv);
}

// KUKA's definition: the joint torque sensors' reading less the torque its model explains for
// the motion (mj_rne: the rigid bodies' M qdd + c + g, without armature and passive forces, as
// cfrc_int's reading is). The step's own acceleration, at the step's start.
void Plant::estimateExternalTorque() noexcept {
  mju_copy(scratch_->qpos, step_qpos_.data(), m_->nq);
  mju_copy(scratch_->qvel, step_qvel_.data(), m_->nv);
  mju_copy(scratch_->qacc, d_->qacc, m_->nv);
  mj_kinematics(nominal_, scratch_);
  mj_comPos(nominal_, scratch_);
  mj_comVel(nominal_, scratch_);
  mj_rne(nominal_, scratch_, 1, inverse_.data());
  for (int i = 0; i < kNq; ++i) {
    out_.tau_external_estimate[i] = out_.tau_measured[i] - inverse_[arm_dof_[i]];
  }
}

void Plant::observe() noexcept {
  if (options_.contact == ContactLaw::kMujoco) readMujocoContact();
  out_.time = d_->time;
  for (int i = 0; i < kNq; ++i) {
    out_.q[i] = d_->qpos[arm_qpos_[i]];
    out_.qd[i] = d_->qvel[arm_dof_[i]];
    // A joint torque sensor sees the link-side wrench through its joint: cfrc_int of the
    // joint's child body on the joint's motion axis (both com-based, so a plain dot product).
    out_.tau_measured[i] = 0;
    for (int k = 0; k < 6; ++k) {
      out_.tau_measured[i] += d_->cdof[6 * arm_dof_[i] + k] * d_->cfrc_int[6 * arm_body_[i] + k];
    }
  }
  // MuJoCo's force/torque sensor is what the parent (flange) exerts on the tool; the sensor
  // reports the load the tool puts on it, the opposite.
  for (int k = 0; k < 3; ++k) {
    out_.ft_force[k] = -d_->sensordata[ft_force_adr_ + k];
    out_.ft_torque[k] = -d_->sensordata[ft_torque_adr_ + k];
  }
  copyMat(block(d_->site_xmat, 9, ft_site_), out_.ft_rotation);
  const int nv = m_->nv;
  mj_jac(m_, d_, jac_.data(), block(jac_.data(), 3, nv), out_.truth.contact_point.data(),
         tool_body_);
  for (int i = 0; i < kNq; ++i) {
    const int col = arm_dof_[i];
    out_.tau_external[i] = jac_[col] * out_.truth.contact_force[0] +
                           jac_[nv + col] * out_.truth.contact_force[1] +
                           jac_[2 * nv + col] * out_.truth.contact_force[2];
  }
  if (push_force_ != std::array<double, 3>{}) {
    mj_jac(m_, d_, jac_.data(), block(jac_.data(), 3, nv), push_point_.data(), tool_body_);
    for (int i = 0; i < kNq; ++i) {
      const int col = arm_dof_[i];
      out_.tau_external[i] += jac_[col] * push_force_[0] + jac_[nv + col] * push_force_[1] +
                              jac_[2 * nv + col] * push_force_[2];
    }
  }
  estimateExternalTorque();
  out_.truth.pad_position = d_->qpos[pad_qpos_];
  out_.truth.pad_velocity = d_->qvel[pad_dof_];
}

const PlantOutput& Plant::step(const PlantCommand& command) noexcept {
  mj_step1(m_, d_);  // positions and velocities of the state at t
  saveStepStart();
  computeGravity();
  actuate(command);
  if (options_.joint_friction != 0.0 || options_.joint_viscous != 0.0) applyMismatch();
  applyContact();
  applyToolPush();
  mj_step2(m_, d_);  // actuation, acceleration, sensors at t; integrate to t + dt
  observe();
  return out_;
}

JointVector Plant::postureForTip(const Vec3& tip_center, const JointVector& seed) const {
  const int nv = m_->nv;
  std::vector<double> jp(static_cast<std::size_t>(3 * nv)), jr(static_cast<std::size_t>(3 * nv));
  const double* n = block(d_->geom_xmat, 9, pad_geom_);
  const double z_des[3] = {-n[2], -n[5], -n[8]};
  JointVector q = seed;
  mju_copy(scratch_->qpos, d_->qpos, m_->nq);
  for (int it = 0; it < kIkIterations; ++it) {
    for (int i = 0; i < kNq; ++i) scratch_->qpos[arm_qpos_[i]] = q[i];
    mj_kinematics(m_, scratch_);
    mj_comPos(m_, scratch_);
    const double* p = block(scratch_->site_xpos, 3, tip_site_);
    const double* r = block(scratch_->site_xmat, 9, tip_site_);
    const double z[3] = {r[2], r[5], r[8]};
    double e[6];
    for (int k = 0; k < 3; ++k) e[k] = tip_center[k] - p[k];
    cross(z, z_des, e + 3);
    if (norm(e) < kIkTolerance && norm(e + 3) < kIkTolerance) return q;
    mj_jacSite(m_, scratch_, jp.data(), jr.data(), tip_site_);
    // dq = J^T (J J^T + lambda I)^-1 e over the arm's columns (6 x 7).
    double jj[36], y[6];
    auto row = [&](int a, int col) {
      return a < 3 ? jp[a * nv + arm_dof_[col]] : jr[(a - 3) * nv + arm_dof_[col]];
    };
    for (int a = 0; a < 6; ++a) {
      for (int b = 0; b < 6; ++b) {
        double s = a == b ? kIkDamping : 0.0;
        for (int i = 0; i < kNq; ++i) s += row(a, i) * row(b, i);
        jj[6 * a + b] = s;
      }
    }
    mju_cholFactor(jj, 6, 0);
    mju_cholSolve(y, jj, e, 6);
    double step_max = 0;
    JointVector dq{};
    for (int i = 0; i < kNq; ++i) {
      for (int a = 0; a < 6; ++a) dq[i] += row(a, i) * y[a];
      step_max = std::max(step_max, std::abs(dq[i]));
    }
    const double scale = step_max > kIkMaxStep ? kIkMaxStep / step_max : 1.0;
    for (int i = 0; i < kNq; ++i) q[i] += scale * dq[i];
  }
  throw SetupError(SetupFault::kConfiguration, "kuka_sim start posture",
                   "postureForTip did not converge");
}

}  // namespace kuka_sim
