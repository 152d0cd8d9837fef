// Whether the drives can fly a Cartesian path: its inverse dynamics evaluated
// along it, every `sample_period_s`, against the drives' torque limit times a
// margin and their velocity limit. Between two samples a smooth quantity f
// strays from its chord by at most h²/8 · max|f''|; the check estimates |f''|
// from the second difference of the neighbouring samples and adds twice that
// estimate to the larger of the two samples, so what lies between samples is
// bounded too (for the sampled torque of a motion of the project's
// polynomials, sampled at 1 ms, this margin is well under 1 N·m).
//
// Allocation-free; works on any MotionPath (a rest-to-rest Motion, a
// pass-through plan).
#pragma once

#include <array>
#include <cmath>

#include "core/status.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {

struct FeasibilityOptions {
  double torque_margin = kDefaultTorqueMargin;
  double sample_period_s = 1e-3;
  bool check_rate = true;  // the drives' velocity limit too
};

/// The figures of one segment, as the check found them.
struct SegmentFeasibility {
  double duration_s = 0.0;
  double peak_speed_m_s = 0.0;
  double peak_accel_m_s2 = 0.0;
  std::array<double, kNumArms> peak_torque_Nm{};   // |tau| bound per drive
  std::array<double, kNumArms> peak_rate_rad_s{};  // |alpha_dot| bound per drive
  bool feasible = true;
};

/// The first violation found: the segment (1-based), the drive (1..3), the
/// time along the path, what was needed and the limit it broke.
struct FeasibilityViolation {
  int segment = 0;
  int arm = 0;
  double t_s = 0.0;
  double needed = 0.0;
  double limit = 0.0;
  bool torque = true;  // false: the velocity limit
};

namespace detail {

struct JointSample {
  Vec3 tau = Vec3::Zero();
  Vec3 rate = Vec3::Zero();
};

/// Inverse kinematics and dynamics of one Cartesian sample.
Result<JointSample> joint_sample(const DeltaKinematics& kin, const InverseDynamics& dyn, const Vec3& p, const Vec3& v,
                                 const Vec3& a);
/// The same from the sample's inverse kinematics, already computed
/// (DeltaKinematics::inverse_motion with its pose terms): the dynamics alone.
Result<JointSample> joint_sample(const InverseDynamics& dyn, const PoseTerms& terms, const JointMotion& jm,
                                 const Vec3& v, const Vec3& a);

/// Takes the samples in time order and keeps the per-segment figures and the
/// first violation.
class FeasibilityAccumulator {
 public:
  FeasibilityAccumulator(const DriveParams& drive, const FeasibilityOptions& opt, SegmentFeasibility* per_segment,
                         int capacity);
  /// Sample i at time t of segment `segment` (0-based).
  void add(int segment, double t_s, const Vec3& v_m_s, const Vec3& a_m_s2, const JointSample& js);
  /// After the last sample: the last interval, with the curvature of the last three samples.
  void finish();
  const FeasibilityViolation& first() const { return first_; }

 private:
  SegmentFeasibility* at(int segment) const;
  void check_interval(double t_mid_s, const JointSample& next);
  void check(int k, double t_mid_s, double tau, double rate);

  SegmentFeasibility* per_segment_;
  int capacity_;
  double tau_limit_;
  double rate_limit_;
  FeasibilityViolation first_{};
  JointSample prev2_{};
  JointSample prev_{};
  JointSample d2_{};  // second differences of the last three samples
  int samples_ = 0;
  int prev_segment_ = 0;
  double prev_t_ = 0.0;
};

}  // namespace detail

/// The options check_feasibility() accepts.
/// @retval kInvalidArgument  a sample period not > 0, or a torque margin outside (0, 1]
Result<void> check_feasibility_options(const FeasibilityOptions& opt);

/// Evaluates `path` every opt.sample_period_s; fills `per_segment` (capacity
/// `capacity`, may be null) and returns the first violation, or one with
/// segment 0 when the path is feasible.
/// @retval an IK or dynamics failure along the path (`index` = the segment)
Result<FeasibilityViolation> check_feasibility(const MotionPath& path, const DeltaKinematics& kin,
                                               const InverseDynamics& dyn, const FeasibilityOptions& opt,
                                               SegmentFeasibility* per_segment, int capacity);

/// The same over piece `piece` alone, at `intervals` equal intervals (for a
/// piece shorter than a few sample periods, which the whole path's sampling
/// would step over).
Result<FeasibilityViolation> check_piece_feasibility(const MotionPath& path, int piece, const DeltaKinematics& kin,
                                                     const InverseDynamics& dyn, const FeasibilityOptions& opt,
                                                     int intervals);

}  // namespace robotenis
