// The software plant of the host-in-the-loop simulation: forward dynamics of
// the DELTA robot (platform point mass, three arms about fixed motor axes,
// three forearms as uniform slender rods) driven by three velocity-servo
// drives (seed eq. 10), with joint friction and 17-bit motor encoders.
//
// An independent physical model, not the controller's inverse dynamics run
// backwards: the equations of motion come from the kinetic energy of a set of
// mass points (two Gauss-Legendre points per forearm, which integrate the
// rod's quadratic kinetic energy exactly), M(q) = Σ m_k J_kᵀ J_k, with the
// velocity-product terms from the points' accelerations, in the redundant
// coordinates q = (x, y, z, α1, α2, α3) with three loop constraints solved by
// one augmented 9×9 system per evaluation (Baumgarte-stabilised) and a
// projection onto the constraint manifold after every integration step.
//
// Frames and signs follow SPEC section 2: z down, gravity +z, α positive
// downward, elbow-out branch at reset.
//
// Fixed-size Eigen only, no allocation after configure(). One 1 ms tick at
// 10 substeps (41 evaluations of the dynamics, 10 projections) costs about
// 7 µs of CPU on a 2.1 GHz x86-64 core, and is bit-for-bit deterministic for
// a given configuration, seed and input sequence.
//
// By default the drive is seed eq. (10) acting in continuous time inside the
// tick and the gear is rigid. PlantOptions::drive and ::gear add what a real
// axis has (the `realistic` preset, realistic_plant_options()): a PI velocity
// loop behind a first-order current loop, an elastic gear with backlash
// between the motor (which carries the encoder) and the arm, a payload the
// controller does not know and a jittered feedback sample.
//
// Not modelled: mechanical end stops (a free arm can swing beyond the joint
// limits), drive faults.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>

#include "core/status.hpp"
#include "params/robot_params.hpp"

namespace robotenis::host_sim {

using Vec3 = Eigen::Matrix<double, 3, 1>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat66 = Eigen::Matrix<double, 6, 6>;
using Mat36 = Eigen::Matrix<double, 3, 6>;

/// Solves the plant's augmented 9×9 system [M Gᵀ; G 0] [q̈; μ] = [r; γ] for
/// q = (x, y, z, α1, α2, α3). Exact block LDLᵀ that uses the system's zero
/// pattern: M's arm block and G's arm block are diagonal (arm i couples only
/// to the platform and to its own loop), all other entries are read.
/// @return false when the system is singular: M not positive definite or G
///         rank-deficient (a parallel singularity); outputs then unusable.
bool solve_augmented(const Mat66& m, const Mat36& g, const Vec6& r, const Vec3& gamma, Vec6& qdd, Vec3& mu);

/// The multibody integration of the plant, when another engine does it (MuJoCo:
/// host_sim/mujoco/mujoco_plant.hpp). Plant keeps what surrounds the mechanism (the
/// drives' eq. 10, friction, brakes, encoders, statistics, truth) and hands the
/// engine the arms' joint torques, evaluated from the state at the start of each
/// substep together with their slope in the arm's rate, and the engine applies that
/// linearisation, τ_i(α̇_i) = τ_i + s_i·(α̇_i − α̇_i,0), at every stage of its
/// integrator: eq. 10 is linear in α̇, so its torque stays as continuous inside the
/// substep as in the plant's own RK4 (a torque held over the substep would lag it
/// by h/2, an error of first order in h). Coordinates as Plant's: q = (x, y, z, α1, α2, α3).
class MultibodyEngine {
 public:
  virtual ~MultibodyEngine() = default;
  /// Puts the mechanism at (q, q̇), a state that closes the loops.
  virtual Result<void> reset(const Vec6& q, const Vec6& qd) = 0;
  /// Advances by `h` under the joint torques `tau` [N·m] on the arms with the slope
  /// `slope` [N·m·s/rad] (<= 0) in each arm's rate, as above; the state after it.
  /// @return false when the engine could not step (its state then unusable)
  virtual bool step(double h, const Vec3& tau, const Vec3& slope, Vec6& q, Vec6& qd) = 0;
  /// q̈ at the current state under `tau`, without stepping.
  virtual void accelerations(const Vec3& tau, Vec6& qdd) = 0;
  /// How far the loops are open now (the engine's own measure). [m]
  virtual double loop_residual_m() const = 0;
  /// T + V by the engine's own model (height = −z). [J]
  virtual double energy_J() = 0;
};

/// Makes an engine for a robot; `scaled` already carries PlantOptions::mass_scale
/// and ::payload_kg in its masses, `substep_s` is the step Plant will take.
class MultibodyEngineFactory {
 public:
  virtual ~MultibodyEngineFactory() = default;
  virtual Result<std::unique_ptr<MultibodyEngine>> make(const RobotParams& scaled, double substep_s) const = 0;
  /// For messages and the run's header ("mujoco").
  virtual const char* name() const = 0;
};

/// The drive's velocity loop. The defaults are seed eq. (10): τ = K_V (α̇_ref − ω)
/// at once. With `integral_gain` > 0 the loop is a PI (τ* = K_P e + K_I ∫e, the
/// integral held while τ* is saturated in the error's direction, zeroed while the
/// drive is disabled); with `current_lag_s` > 0 the torque follows the saturated
/// demand τ* through a first-order lag, τ̇ = (τ* − τ) / T_c (the current loop).
/// ω is the motor's rate (the arm's with a rigid gear).
struct DriveLoopOptions {
  /// K_P [N·m·s/rad], joint side; 0 = the robot file's K_V.
  double proportional_gain_Nms_per_rad = 0.0;
  /// K_I [N·m/rad], joint side; 0 = a P loop (eq. 10); < 0 = the robot file's
  /// (DriveParams::velocity_integral_gain_Nm_per_rad, 0 for the reference robot).
  double integral_gain_Nm_per_rad = -1.0;
  /// T_c [s], >= 0; 0 = the torque follows the demand at once.
  double current_lag_s = 0.0;
};

/// The gear between motor and arm. Rigid by default. With `stiffness` > 0 the
/// motor is a body of its own (inertia `motor_inertia`, taken out of the arm's
/// I_t, which the robot file gives for arm and rotor together) joined to the arm
/// by a torsional spring-damper with a dead band of `backlash` (total play):
/// τ_g = k·(x − b·tanh(x/b)) + c·tanh²(x/b)·ẋ, x = θ_motor − α, b = backlash/2
/// (a smooth dead band: its stiffness rises from 0 inside the play to k outside,
/// and the damper acts with it; b = 0 is a plain spring-damper). The encoder
/// then reads the motor, as a motor encoder does. All on the joint side.
struct GearOptions {
  double stiffness_Nm_per_rad =
      -1.0;                          ///< k; 0 = rigid; < 0 = the robot file's (DriveParams::gear_stiffness_Nm_per_rad)
  double damping_Nms_per_rad = 0.0;  ///< c, >= 0; 0 = the robot file's (DriveParams::gear_damping_Nms_per_rad)
  double backlash_rad = 0.0;         ///< total play, >= 0
  double motor_inertia_kgm2 = 0.0;   ///< rotor + gearbox, in (0, I_t) when elastic; 0 = the robot file's, else I_t / 3
};

struct PlantOptions {
  /// Every mass and inertia of the plant (m_a, I_t, m_b, m_c) is multiplied by
  /// this factor; the controller keeps its nominal model. Must be > 0.
  double mass_scale = 1.0;
  /// Joint viscous friction B: torque −B·α̇ on each arm. [N·m·s/rad], >= 0.
  double friction_viscous_Nms_per_rad = 0.0;
  /// Joint Coulomb friction C: torque −C·tanh(α̇/ε) on each arm. [N·m], >= 0.
  /// The sign function is regularised by tanh so that the right-hand side
  /// stays smooth for RK4; below |α̇| ≈ ε the friction acts as a viscous
  /// term of slope C/ε (it cannot hold an arm perfectly still).
  double friction_coulomb_Nm = 0.0;
  /// ε of the regularised Coulomb sign. [rad/s], > 0. With the defaults the
  /// slope C/ε stays far below the stability limit of RK4 at 10 kHz.
  double coulomb_smoothing_rad_s = 0.01;
  /// Encoder noise: each sample gets a uniform offset in [−N, +N] motor
  /// counts before quantisation. [counts], >= 0. 0 = ideal encoder.
  double encoder_noise_counts = 0.0;
  /// The feedback sample's time jitter: each encoder sample is taken at the
  /// tick's end plus an offset uniform in [−J, +J] (extrapolated with the
  /// encoder shaft's rate). [s], in [0, 100 µs]. 0 = sampled on the tick.
  double feedback_jitter_s = 0.0;
  /// A payload on the platform that the controller's model does not know:
  /// added to m_c after `mass_scale`. [kg], >= 0.
  double payload_kg = 0.0;
  DriveLoopOptions drive{};
  GearOptions gear{};
  /// RK4 steps per control period (1 ms by default). >= 1; 10 gives 10 kHz.
  int substeps = 10;
  /// Seed of the plant's own PRNG (splitmix64), for the encoder noise.
  std::uint64_t seed = 0x5eed;
  /// Baumgarte stabilisation of the constraint accelerations:
  /// φ̈ = −2ζω φ̇ − ω² φ. [rad/s] and [-]. The projection after every step
  /// does the real work; this only damps drift inside the RK4 stages.
  double baumgarte_omega_rad_s = 50.0;
  double baumgarte_zeta = 1.0;
  /// Holding brakes in the dynamics (off for a bare plant; the simulated
  /// robot, SimulatedRobot, turns them on). Each arm's brake is applied while
  /// its drive is not enabled, `brake_delay_s` after the drive let go (a
  /// spring-applied brake's engagement time), with the torque
  /// −T_b·tanh(α̇/ε_b), T_b = `brake_torque_Nm` (joint side); below ε_b it acts
  /// as a viscous term of slope T_b/ε_b (stable for RK4 at 10 kHz down to a
  /// joint inertia of 0.04 kg m²). Plant::braked_still() tells when every arm is
  /// held: the drive sides then stop integrating, as a brake that has bitten
  /// holds. The defaults are assumed for the reference robot (docs/fault-matrix.md):
  /// 10 N m at the motor (a holding brake of the motor's class) x the gear 10,
  /// engaging 15 ms after the drive lets go.
  /// A drive disabled by its master keeps its velocity loop at zero until the
  /// brake has engaged (a servo drive's brake control: torque off only once the
  /// brake holds), so a stop does not let the arm sag; a drive that lets go at
  /// once (DriveInput::let_go: a fault) leaves the arm free for the delay.
  bool brakes = false;
  double brake_torque_Nm = 100.0;
  double brake_delay_s = 0.015;
  double brake_smoothing_rad_s = 0.1;
  /// Another engine for the multibody integration; null = the plant's own RK4
  /// (the default, bit-for-bit as before). It takes eq. 10 drives and rigid gears
  /// only: configure() refuses a PI loop, a current lag or an elastic gear with it.
  std::shared_ptr<const MultibodyEngineFactory> engine;
};

/// The `realistic` preset (SPEC section 5's drives as they behave; the figures are
/// assumed for the reference robot's class of axis, docs/realistic-plant.md):
/// a PI velocity loop (K_P = K_V, K_I the robot file's or else an integral corner
/// at 20 rad/s) behind a 250 µs current
/// loop; a gear of 100 kN·m/rad with 2 arcmin of play and the rotor's 0.02 kg·m²
/// (joint side) on the motor side; Coulomb 1 N·m and viscous 0.2 N·m·s/rad; a
/// +100 g payload; ±1 count of encoder noise and ±20 µs of sample jitter.
PlantOptions realistic_plant_options(const RobotParams& params);

/// An arm braked and slower than this is held by its brake (static friction). [rad/s]
inline constexpr double kBrakeHeldRate_rad_s = 0.02;

/// What the three drives are told to do (joint side), held constant over a
/// tick. A disabled drive produces no torque: its arm is free (with brakes:
/// once they have engaged, unless it let go at once).
struct DriveInput {
  std::array<double, kNumArms> velocity_ref_rad_s{};
  std::array<bool, kNumArms> enabled{};
  /// The drive's power stage went off at once (a fault), not on its master's command.
  std::array<bool, kNumArms> let_go{};
};

/// The plant's true state, for logging and for checking the controller.
struct PlantTruth {
  double time_s = 0.0;
  Vec3 p_m = Vec3::Zero();     // platform centre (tool point)
  Vec3 v_mps = Vec3::Zero();   // ṗ
  Vec3 a_mps2 = Vec3::Zero();  // p̈ from the last evaluation of the dynamics
  std::array<double, kNumArms> alpha_rad{};
  std::array<double, kNumArms> alpha_dot_rad_s{};
  std::array<double, kNumArms> alpha_ddot_rad_s2{};  // from the last evaluation
  std::array<double, kNumArms> drive_torque_Nm{};    // servo torque of the last evaluation
  /// The motor's angle and rate (joint side); the arm's with a rigid gear.
  std::array<double, kNumArms> motor_rad{};
  std::array<double, kNumArms> motor_rad_s{};
};

struct PlantStats {
  std::uint64_t ticks = 0;
  std::uint64_t substeps = 0;
  /// Substeps whose drive torque hit the torque limit (at any RK4 stage).
  std::array<std::uint64_t, kNumArms> torque_saturated_substeps{};
  /// Ticks with at least one saturated substep.
  std::array<std::uint64_t, kNumArms> torque_saturated_ticks{};
  /// Ticks whose velocity reference was clamped to the velocity limit.
  std::array<std::uint64_t, kNumArms> velocity_ref_clamped_ticks{};
  /// RK4 steps in which the augmented system was singular (a parallel
  /// singularity: the forearms no longer hold the platform).
  std::uint64_t singular_steps = 0;
  /// Largest constraint drift (| |C_i − B_i| − L_b |) that a projection
  /// removed after an RK4 step. [m] After the projection the residual is of
  /// the order of this value squared; constraint_residual_m() measures it.
  /// With an engine (PlantOptions::engine): the largest loop gap it left after a step.
  double max_constraint_drift_m = 0.0;
};

class Plant {
 public:
  /// The reference robot with default options, at rest at the workspace centre.
  Plant();

  /// Takes a robot and plant options (checked), then resets to rest at the
  /// workspace centre. Also clears statistics, work accumulators, the drive
  /// input (disabled), the external torques and the PRNG (to `seed`).
  /// @retval kOk               configured
  /// @retval kInvalidArgument  `what` names the bad parameter or option
  /// @retval kUnreachable      the workspace centre has no IK solution
  Result<void> configure(const RobotParams& params, const PlantOptions& options);

  /// Puts the platform at `p0_m` moving at `v0_mps`, arms on the elbow-out
  /// branch with consistent α̇, drives keep their last input. Clears time,
  /// statistics and work accumulators (not the PRNG).
  /// @retval kOk               done
  /// @retval kInvalidArgument  a coordinate is not finite
  /// @retval kUnreachable      a forearm cannot reach `p0_m` (state unchanged)
  /// @retval kNearSingular     the arm velocities are undefined there (d·e ≈ 0)
  Result<void> reset(const Vec3& p0_m, const Vec3& v0_mps = Vec3::Zero());

  /// The drive input used from the next tick() on (held over the tick).
  /// @retval kInvalidArgument  a velocity is not finite (nothing changes)
  Status set_drive_input(const DriveInput& in);

  /// Extra joint torques (disturbances, test excitations), added to the drive
  /// torques of the arms; held until changed. [N·m]
  /// @retval kInvalidArgument  a value is not finite (nothing changes)
  Status set_external_torque_Nm(const std::array<double, kNumArms>& tau);

  /// A drive that no longer delivers its torque: the torque limit of arm
  /// `axis` (0-based) becomes `scale` (in [0, 1]) times the drive's limit
  /// (0: no torque at all, the arm is free while the drive still reports
  /// itself enabled). Held until changed; reset by configure().
  /// @retval kInvalidArgument  axis out of range or scale outside [0, 1]
  Status set_torque_limit_scale(int axis, double scale);

  /// Integrates one control period (`substeps` RK4 steps), then samples the
  /// encoders. Never allocates.
  void tick();

  /// Re-evaluates the dynamics at the current state and input, so that the
  /// accelerations and torques in truth() describe this instant.
  void evaluate_now();

  const PlantTruth& truth() const { return truth_; }
  const PlantStats& stats() const { return stats_; }
  const PlantOptions& options() const { return opt_; }
  const RobotParams& params() const { return params_; }
  const DriveInput& drive_input() const { return input_; }
  /// Every drive disabled, every brake engaged and every arm slower than
  /// `rate_rad_s`; always true without brakes in the dynamics.
  bool braked_still(double rate_rad_s) const;

  /// The encoder sample taken at the end of the last tick (or at reset):
  /// quantised motor counts, and the joint angle they stand for,
  /// counts / (counts_per_rev · gear) · 2π.
  const std::array<std::int64_t, kNumArms>& encoder_counts() const { return counts_; }
  const std::array<double, kNumArms>& measured_joint_rad() const { return measured_rad_; }
  /// One encoder count on the joint side: 2π / (counts_per_rev · gear). [rad]
  double encoder_step_rad() const;

  /// T + V of the plant (with its scaled masses), height = −z. [J]
  double energy_J() const;
  /// max_i | |C_i − B_i| − L_b |; with an engine, its own measure of the open loops. [m]
  double constraint_residual_m() const;
  /// Work done on the arms since reset: by the drives, by the external
  /// torques, and dissipated by friction (>= 0). Integrated with the state.
  double drive_work_J() const { return y_[kWDrive]; }
  double external_work_J() const { return y_[kWExt]; }
  double friction_work_J() const { return y_[kWFric]; }
  /// Energy the gear's damper has dissipated since reset (>= 0). [J]
  double gear_damping_work_J() const { return y_[kWGear]; }
  /// The gear spring's stored energy, k·(x²/2 − b²·ln cosh(x/b)) per arm. [J]
  double gear_spring_energy_J() const;
  /// Whether the motor is a body of its own (an elastic gear).
  bool elastic_gear() const { return opt_.gear.stiffness_Nm_per_rad > 0.0; }
  /// The engine that integrates the mechanism (PlantOptions::engine), null for the plant's own.
  MultibodyEngine* engine() { return engine_.get(); }

 private:
  // State vector: q (6), q̇ (6), work by drives, by external torques, by
  // friction; then per arm the motor's angle and rate (used with an elastic
  // gear), the PI loop's integral and the current loop's torque (used with a
  // lag); the gear damper's work.
  static constexpr int kWDrive = 12;
  static constexpr int kWExt = 13;
  static constexpr int kWFric = 14;
  static constexpr int kMotorPos = 15;
  static constexpr int kMotorVel = 18;
  static constexpr int kIntegral = 21;
  static constexpr int kTorque = 24;
  static constexpr int kWGear = 27;
  static constexpr int kN = 28;
  using State = Eigen::Matrix<double, kN, 1>;

  // Per-arm kinematic quantities at a configuration q.
  struct ArmKin {
    Vec3 d;   // C_i − B_i
    Vec3 e;   // ∂B_i/∂α_i
    Vec3 ep;  // ∂e_i/∂α_i
  };
  using Kin = std::array<ArmKin, kNumArms>;

  struct Eval {
    Vec6 qdd;
    std::array<double, kNumArms> tau_drive;
    std::array<bool, kNumArms> saturated;
    bool solved;  // false: the augmented system was singular
  };

  struct Trig {
    std::array<double, kNumArms> s, c;  // sin α_i, cos α_i
  };
  static void trig_of(const Vec6& q, Trig& t);
  // sin/cos at q from those at a nearby q_base (the RK4 stages of one step).
  static void trig_shift(const Trig& base, const Vec6& q_base, const Vec6& q, Trig& t);
  void arm_kinematics(const Vec6& q, const Trig& t, Kin& k) const;
  // M = Σ m_k J_kᵀ J_k over the mass points plus the arms' I_t.
  void mass_matrix(const Kin& k, Mat66& m) const;
  // Constraint Jacobian of φ_i = ½(|d_i|² − L_b²): row i = [d_iᵀ, −d_i·e_i at α_i].
  static void constraint_jacobian(const Kin& k, Mat36& g);
  State derivative(const State& y, const Trig& trig, Eval& ev) const;
  // Arm i's drive (its loop, current lag and saturation) and gear: the torque on the arm. Fills
  // the drive's and the gear's state derivatives in `dy`, the drive torque in `ev`, and adds the
  // drive's power and the gear damper's to `p_drive`, `p_gear`.
  double axis_torque(int i, const State& y, double ad, State& dy, Eval& ev, double& p_drive, double& p_gear) const;
  // Returns false when an evaluation met a singular augmented system.
  bool rk4_step(double h, std::array<bool, kNumArms>& saturated);
  // The engine of PlantOptions::engine for the configured robot (none without).
  Result<void> make_engine();
  // One substep by the engine: the torques at the current state, held over `h`.
  bool engine_step(double h, std::array<bool, kNumArms>& saturated);
  // Arm i's joint torque (drive through the gear, external, minus friction and brake), and the powers.
  double joint_torque(int i, const State& y, double ad, State& dy, Eval& ev, double& p_drive, double& p_gear,
                      double& p_ext, double& p_fric, double& tau_f) const;
  // d(drive torque)/dα̇ and d(friction + brake torque)/dα̇ of arm i at rate `ad` (rigid gear, P loop).
  void torque_slopes(int i, double ad, bool saturated, double& drive, double& friction) const;
  bool brake_engaged(int i) const;
  bool holding_for_brake(int i) const;  // disabled by its master, its brake not yet engaged
  void project();
  void sample_encoders();
  void publish_truth(const Eval& ev);
  std::uint64_t next_random();

  RobotParams params_{};
  PlantOptions opt_{};
  // Scaled physical constants.
  double m_a_ = 0.0, I_t_ = 0.0, m_b_ = 0.0, m_c_ = 0.0, g_ = 0.0;
  std::array<double, kNumArms> cos_theta_{}, sin_theta_{};
  double counts_per_joint_rad_ = 0.0;
  // Σ_k over one forearm's mass points of m_k s², m_k s(1−s), m_k (1−s)²,
  // m_k s and m_k (1−s): the coefficients of J_kᵀ J_k and J_kᵀ.
  struct PointSums {
    double pp = 0.0, pa = 0.0, aa = 0.0, p = 0.0, a = 0.0;
  };
  PointSums pt_{};

  State y_ = State::Zero();
  std::uint64_t tick_count_ = 0;
  DriveInput input_{};
  double ki_ = 0.0;                                 // the velocity loop's K_I
  double kp_ = 0.0;                                 // the velocity loop's K_P
  double I_arm_ = 0.0;                              // the arm's inertia without the rotor (I_t with a rigid gear)
  double J_motor_ = 0.0;                            // the rotor's (0 with a rigid gear)
  std::array<double, kNumArms> vel_ref_clamped_{};  // the input after clamping
  std::array<double, kNumArms> external_torque_{};
  std::array<double, kNumArms> torque_scale_{1.0, 1.0, 1.0};
  // Time since each drive let go (0 while enabled); the robot starts with its brakes on.
  std::array<double, kNumArms> disabled_s_{kBrakesOn_s, kBrakesOn_s, kBrakesOn_s};
  static constexpr double kBrakesOn_s = 1e9;
  std::uint64_t rng_state_ = 0;

  std::unique_ptr<MultibodyEngine> engine_;

  PlantTruth truth_{};
  PlantStats stats_{};
  std::array<std::int64_t, kNumArms> counts_{};
  std::array<double, kNumArms> measured_rad_{};
};

}  // namespace robotenis::host_sim
