#pragma once
// The simulated KUKA LBR iiwa 14 with its F/T sensor, tool and soft pad (MuJoCo 2.2.2): one
// 1 ms step per FRI period. Two contact laws: by default an explicit Hertz + Hunt-Crossley +
// bristle-friction law written here from the equations (not the planner's code), so that the
// plant is an independent check of the planner's contact model; or MuJoCo's own soft
// constraint contact calibrated to the Hertz pad at the task force, a law the planner does not
// share. Model-mismatch options make the arm differ from the one the emulated KUKA controller
// and the firmware believe in. See ../shared/SIMULATOR.md.
//
// Frames: world = robot base, z up. Vectors are world-frame unless named otherwise; 3x3
// matrices are row-major. Units SI.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "config/contact.hpp"
#include "config/robot.hpp"
#include "config/tools/sim.hpp"

struct mjModel_;
struct mjData_;

namespace kuka_sim {

inline constexpr int kNq = config::robot::kNq;
using JointVector = std::array<double, kNq>;
using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;  ///< row-major

/// FRI client command modes the plant emulates.
enum class ControlMode : std::uint8_t {
  kTorque,    ///< tau = tau_cmd + G(q) + K_j (q_cmd - q) - D_j qd
  kPosition,  ///< tau = G(q) + K_p (q_cmd - q) - D_p qd (stiff; stands in for KUKA's servo)
  /// tau = G(q) + J^T W - D qd, W a Cartesian impedance wrench about the tip's pose at the
  /// first step in this mode, moved back along the tool axis (config::sim::kCompliantHold*,
  /// kCompliantRetract*): the robot application's compliant retract and hold after the FRI
  /// motion has ended. q_cmd is not used.
  kCompliantHold,
};

/// Which law makes the tip/pad contact force.
enum class ContactLaw : std::uint8_t {
  kHertz,   ///< explicit Hertz + Hunt-Crossley + bristle friction through xfrc_applied
  kMujoco,  ///< MuJoCo's soft contact (solref/solimp, elliptic cone, MuJoCo's friction)
};

[[nodiscard]] const char* toString(ContactLaw law) noexcept;

/// One FRI period's command.
struct PlantCommand {
  ControlMode mode = ControlMode::kTorque;
  JointVector q_cmd{};    ///< [rad] commanded (impedance set-point) joint position
  JointVector tau_cmd{};  ///< [N m] torque overlay (torque mode only)
  /// [m] static offset of the pad along its normal, added to the pulse (set-up and tests:
  /// raising the pad into a still tip presses quasi-statically).
  double pad_offset = 0.0;
};

/// A smooth relative map over the pad's top face, 1 + g_u u + g_v v + r sin(2 pi u / l)
/// sin(2 pi v / l), with (u, v) [m] in-plane coordinates about the face's centre (pad axes).
/// Floored at kMinScale so that a steep gradient never makes a property vanish.
struct SmoothMap {
  static constexpr double kMinScale = 0.05;  ///< [-]
  double grad_u = 0.0;                       ///< [1/m]
  double grad_v = 0.0;                       ///< [1/m]
  double ripple = 0.0;                       ///< [-] amplitude of the sine pattern
  double wavelength = 0.05;                  ///< [m]
  [[nodiscard]] double scale(double u, double v) const noexcept;
};

/// The surface of one run (defaults: config::contact and config::sim).
struct SurfaceParams {
  double young_modulus = config::contact::kYoungModulus;      ///< [Pa] E
  double poisson = config::contact::kPoisson;                 ///< [-] nu
  double friction = config::contact::kFriction;               ///< [-] mu
  double viscous = config::contact::kDamping;                 ///< [N s/m] k_d
  double hunt_crossley = config::sim::kHuntCrossleyDamping;   ///< [s/m] alpha
  double bristle_stiffness = config::sim::kBristleStiffness;  ///< [N/m]
  /// Outward unit normal of the pad's top face; the pad is tilted about the centre of its top
  /// face (config::contact::kPoint) at construction. Not changeable by setSurface().
  Vec3 normal{config::contact::kNormal.x, config::contact::kNormal.y, config::contact::kNormal.z};
  SmoothMap stiffness_map;                                ///< E(u, v) = E map(u, v)
  SmoothMap friction_map;                                 ///< mu(u, v) = mu map(u, v)
  double pulse_amplitude = config::sim::kPulseAmplitude;  ///< [m] along the normal, 0 = static
  double pulse_frequency = config::sim::kPulseFrequency;  ///< [Hz]
  /// [rad] A sin(w t + phase): where in its cycle the pad is when the tool meets it (on a cell,
  /// anywhere; the landing must hold at every phase).
  double pulse_phase = 0.0;
};

/// Controller-side options of the emulation (defaults: config::sim).
struct SimOptions {
  JointVector joint_stiffness = config::sim::kJointStiffness;  ///< [N m/rad] K_j
  JointVector joint_damping = config::sim::kJointDamping;      ///< [N m s/rad] D_j
  JointVector position_stiffness = config::sim::kPositionStiffness;
  JointVector position_damping = config::sim::kPositionDamping;
  double pad_stiffness = config::sim::kPadStiffness;  ///< [N/m]
  double pad_damping = config::sim::kPadDamping;      ///< [N s/m]
  ContactLaw contact = ContactLaw::kHertz;
  // Model mismatch: the physics differs, the emulation's G(q) stays the nominal model's.
  double mass_scale = config::sim::kMassScale;          ///< [-] links 1-7 mass and inertia
  double com_offset = config::sim::kComOffset;          ///< [m] along each link's own x axis
  double joint_friction = config::sim::kJointFriction;  ///< [N m] F_c tanh(qd / v_s)
  double joint_viscous = config::sim::kJointViscous;    ///< [N m s/rad] extra, every joint
  /// The emulated KUKA compensates the mismatched arm's own G(q) (its model is right, only the
  /// firmware's is off) instead of the nominal one (the arm is not what KUKA was told either).
  bool compensate_true_gravity = false;
};

/// MuJoCo's contact as calibrated at construction (ContactLaw::kMujoco; zeros otherwise).
struct MujocoContactCalibration {
  double reference_force = 0.0;  ///< [N] the working point (config::task::kNormalForce)
  double reference_depth = 0.0;  ///< [m] Hertz depth of it at the configured modulus
  double impedance = 0.0;        ///< [-] solimp's d at that depth
  double inverse_weight = 0.0;   ///< [1/kg] MuJoCo's A of the tip/pad pair (invweight0 sum)
  double stiffness = 0.0;        ///< solref[0] = -stiffness at the configured modulus
  double damping = 0.0;          ///< solref[1] = -damping (Hunt-Crossley's at the point)
  double modulus = 0.0;          ///< [Pa] the modulus calibrated for (scaled from at run time)
};

/// What the simulator knows and a real cell would not (for scoring and tests), all at the
/// instant of the forces applied during the last step, i.e. its start (1 ms before q, qd).
struct GroundTruth {
  bool in_contact = false;
  bool sticking = false;          ///< bristle below its slip force
  double indentation = 0.0;       ///< [m] d = R - distance of the tip centre from the face
  double indentation_rate = 0.0;  ///< [m/s] dd/dt
  double normal_force = 0.0;      ///< [N] F_n >= 0
  double tangential_force = 0.0;  ///< [N] |F_t|
  Vec3 contact_force{};           ///< [N] exerted by the pad ON the tool
  Vec3 contact_point{};           ///< [m] tip centre - R n
  Vec3 normal{};                  ///< pad face normal (moves with tilt only)
  Vec3 tangential_velocity{};     ///< [m/s] of the tip's contact point relative to the pad
  double local_modulus = 0.0;     ///< [Pa] E(u, v) at the contact point
  double local_friction = 0.0;    ///< [-] mu(u, v)
  Vec3 tip_position{};            ///< [m] tip sphere centre
  Mat3 tool_rotation{};           ///< flange/tool frame in world
  Vec3 tip_velocity{};            ///< [m/s] of the tip centre
  double pad_position = 0.0;      ///< [m] slide along the normal (end of step), 0 = rest
  double pad_velocity = 0.0;      ///< [m/s] (end of step)
};

/// The plant's output after a step (what the FRI monitoring message and the RDT stream carry,
/// plus the ground truth).
struct PlantOutput {
  double time = 0.0;           ///< [s] simulated time at the end of the step
  JointVector q{};             ///< [rad] (end of step)
  JointVector qd{};            ///< [rad/s] (end of step)
  JointVector tau_applied{};   ///< [N m] motor torques after limits (during the step)
  JointVector tau_measured{};  ///< [N m] joint torque sensors: link-side torque through joints
  /// [N m] J_p^T F of the true contact force on the tool (the torque it exerts on the joints).
  /// KUKA's estimate, measured minus model torque, is its negative in statics.
  JointVector tau_external{};
  /// [N m] KUKA's external torque: tau_measured - ID(q, qd, qdd) of the model the emulated
  /// controller believes (SimOptions::compensate_true_gravity), at the step's start. With that
  /// model right it is -J^T F of every external force on the arm (gear friction and the
  /// armature stay on the motor side of the torque sensors); with it wrong (a wrong load, a
  /// heavier arm) it carries the model's error, as a real robot's does in free air.
  JointVector tau_external_estimate{};
  JointVector tau_gravity{};    ///< [N m] G(q) the emulation compensated during the step
  bool torque_limited = false;  ///< some joint hit config::robot tau_max
  /// F/T sensor at the flange/tool interface, sensor frame (= flange frame): the load the tool
  /// applies to the sensor, so it includes the tool's weight and inertia (tare it), and a
  /// pad pressing up on the tip reads as that contact force.
  Vec3 ft_force{};     ///< [N]
  Vec3 ft_torque{};    ///< [N m] about the sensor origin
  Mat3 ft_rotation{};  ///< sensor frame in world (instant of the reading)
  GroundTruth truth;
};

/// Owns the MuJoCo model and data. Construction loads and checks the model (throws on error);
/// step() is noexcept, deterministic and allocation-free.
class Plant {
 public:
  static constexpr double kDt = config::sim::kTimeStep;

  explicit Plant(const std::string& model_path, const SurfaceParams& surface = {},
                 const SimOptions& options = {});
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  /// At rest at q0, t = 0, pad at its rest position, bristle relaxed; output() refreshed.
  void reset(const JointVector& q0);

  /// Advances one period kDt.
  const PlantOutput& step(const PlantCommand& command) noexcept;

  [[nodiscard]] const PlantOutput& output() const noexcept { return out_; }
  [[nodiscard]] const SurfaceParams& surface() const noexcept { return surface_; }
  [[nodiscard]] const SimOptions& options() const noexcept { return options_; }
  [[nodiscard]] const MujocoContactCalibration& mujocoContact() const noexcept {
    return calibration_;
  }

  /// Material and pulse of the surface from now on (e.g. a stiffness jump); the tilt is kept.
  void setSurface(const SurfaceParams& surface) noexcept;
  /// The pad is gone from under the tool from now on (a fault drill): no contact, with either
  /// law; the truth still records the geometry against the face where it was.
  void removePad() noexcept;
  [[nodiscard]] bool padRemoved() const noexcept { return pad_removed_; }
  /// From now on a force `force` [N] (world) pushes the tool at the point `height` [m] above the
  /// tip centre on its axis (a fault drill; zero force: no push). The robot's external torque
  /// sees it, as a real arm's would; the truth's contact force does not.
  void setToolPush(const std::array<double, 3>& force, double height) noexcept;

  /// Set-up helper (allocates, not for the loop): joint positions that put the tip centre at
  /// `tip_center` with the tool axis along -normal (damped least squares from `seed`).
  /// Throws if it does not converge to 1e-9 m.
  [[nodiscard]] JointVector postureForTip(const Vec3& tip_center, const JointVector& seed) const;

 private:
  void computeGravity() noexcept;  // g_ <- G(q) of all dofs (arm and pad slide), nominal model
  void applyContact() noexcept;    // contact law -> xfrc_applied, truth contact fields
  void applyToolPush() noexcept;   // the tool push -> xfrc_applied (after applyContact)
  void applyMismatch() noexcept;   // joint friction and extra damping -> qfrc_applied
  void setUpMismatch();            // scales the links of m_ (nominal_ keeps the original)
  void setUpMujocoContact();       // enables the tip/pad pair and calibrates it
  void setMujocoMaterial(double u, double v) noexcept;  // solref, friction at (u, v)
  void readMujocoContact() noexcept;                    // truth contact force from MuJoCo's contact
  void actuate(const PlantCommand& command) noexcept;
  void compliantHoldTorque() noexcept;     // hold_tau_ <- J^T W of the compliant hold
  void observe() noexcept;                 // out_ from the data after mj_step2 (or mj_forward)
  void saveStepStart() noexcept;           // step_qpos_, step_qvel_ <- the state at t
  void estimateExternalTorque() noexcept;  // out_.tau_external_estimate (after tau_measured)

  mjModel_* m_ = nullptr;
  mjModel_* nominal_ = nullptr;  // the model the emulated controller believes (G(q)), or m_
  mjData_* d_ = nullptr;
  mjData_* scratch_ = nullptr;  // gravity and IK evaluations
  SurfaceParams surface_;
  bool pad_removed_ = false;
  std::array<double, 3> push_force_{};  // [N] world
  double push_height_ = 0.0;            // [m] above the tip centre
  std::array<double, 3> push_point_{};  // [m] world, where it acted this step
  SimOptions options_;
  PlantOutput out_;

  // Model indices, resolved at construction.
  int tool_body_ = -1, pad_body_ = -1, pad_geom_ = -1, tip_geom_ = -1, tip_site_ = -1;
  int ft_site_ = -1;
  int pad_joint_ = -1, pad_qpos_ = -1, pad_dof_ = -1, pad_actuator_ = -1;
  int ft_force_adr_ = -1, ft_torque_adr_ = -1;
  std::array<int, kNq> arm_qpos_{}, arm_dof_{}, arm_actuator_{}, arm_body_{};
  double tip_radius_ = 0.0;
  double pad_mass_ = 0.0;  // [kg] slide inertia (body + armature) for the feed-forward

  MujocoContactCalibration calibration_;
  Vec3 bristle_{};           // [m] tangential deflection, kept in the face plane
  std::vector<double> g_;    // nv: gravity torques
  std::vector<double> jac_;  // 3 x nv: contact-point Jacobian
  // The compliant hold: its pose (tip centre, tool rotation), taken at its first step.
  bool holding_compliant_ = false;
  int hold_steps_ = 0;  // steps since it began
  Vec3 hold_tip_{};
  Mat3 hold_rotation_{};
  JointVector hold_tau_{};  // [N m] J^T W of this step
  // The state at the step's start (mj_step2 leaves qpos, qvel at its end), for the inverse
  // dynamics of KUKA's external torque.
  std::vector<double> step_qpos_, step_qvel_, inverse_;
};

}  // namespace kuka_sim
