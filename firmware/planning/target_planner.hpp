// Planning a run-time target: from the desired state of the tick at which the
// new plan takes over (position, velocity, acceleration and jerk, so that
// nothing jumps), one degree-7 piece through the target's position and
// velocity at its arrival time (acceleration and jerk zero there), then one
// back to rest at the ready point, as short as the limits allow (a bounded
// search over its duration). The whole plan, the way back included, must keep
// the speed and acceleration limits along the curve (PolySegment::peaks, with
// bounds between the samples) and pass validate_path (workspace, joint limits
// and rates, the torque the drives must give); otherwise the target is
// rejected and the plan in force goes on untouched, bit for bit.
//
// Two plan buffers: the one in force and the candidate, swapped on acceptance.
// Bounded in time (every search has a fixed number of steps), allocation-free,
// deterministic. Storage: two TargetPlans of two pieces, about 0.8 kB.
#pragma once

#include <array>
#include <cstdint>

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"
#include "planning/pass_through.hpp"
#include "planning/poly_segment.hpp"
#include "planning/target.hpp"
#include "trajectory/motion_path.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {

inline constexpr int kDefaultTargetMinLeadTicks = 2;
inline constexpr double kDefaultTargetHorizon_s = 2.0;
inline constexpr double kDefaultTargetValidationSpacing_s = 2e-3;

struct TargetPlannerConfig {
  double v_max_m_s = kDefaultSpeedLimit_m_s;
  double a_max_m_s2 = kDefaultAccelLimit_m_s2;
  /// A target must arrive at least this many control periods after the tick that decides on it.
  int min_lead_ticks = kDefaultTargetMinLeadTicks;
  /// ... and at most this far ahead [s].
  double horizon_s = kDefaultTargetHorizon_s;
  /// The torque the plan may need, as a share of the drives' limit (validate_path).
  double torque_margin = kDefaultTorqueMargin;
  /// Spacing of the samples at which the speed and acceleration are checked [s]
  /// (PolySegment::peaks, with its bound between samples) ...
  double check_spacing_s = 1e-3;
  /// ... and of validate_path's samples (workspace, joints, joint rates, torque,
  /// each with its bound between samples; at least 64 a piece) [s]: every 2 ms
  /// halves the planning time of 1 ms, and the dense check of the tests finds
  /// every accepted plan within its limits.
  double validation_spacing_s = kDefaultTargetValidationSpacing_s;
};

/// @retval kInvalidArgument  a field out of its domain (`what` says which)
Result<void> validate(const TargetPlannerConfig& config);

/// The pieces of a target plan: to the target, then back to rest at the ready point.
inline constexpr int kTargetPlanPieces = 2;

/// A plan as the controller flies it: time 0 is the tick it takes over at.
/// Segment 0 is the way to the target, segment 1 the way back; a plan that
/// only holds at the ready point is one resting piece of segment 1.
class TargetPlan final : public MotionPath {
 public:
  /// Resting at `p_m` (one piece of `duration_s`).
  void set_hold(const Vec3& p_m, double duration_s);
  /// Through the target, then back to rest at `rest_m` (where `back` ends).
  void set(const PolySegment& to_target, const PolySegment& back, const Vec3& rest_m);
  /// One piece alone, as it is (for validating a piece on its own).
  void set_piece(const PolySegment& piece);

  double duration_s() const override;
  int segment_count() const override { return kTargetPlanPieces; }
  int piece_count() const override { return count_; }
  double piece_start_s(int i) const override;
  int segment_of_piece(int i) const override { return count_ == 1 ? 1 : i; }
  int piece_at(double t_s, int hint) const override;
  /// After the end of a plan that ends at rest (a hold, a target plan): at rest at its end point, exactly.
  CartesianSample eval(double t_s, int hint) const override;
  Vec3 start_point() const override { return pieces_[0].start(); }
  Vec3 end_point() const override { return rest_; }

  bool has_target() const { return count_ == kTargetPlanPieces; }
  const PolySegment& piece(int i) const { return pieces_[static_cast<std::size_t>(i)]; }

 private:
  std::array<PolySegment, kTargetPlanPieces> pieces_{};
  Vec3 rest_ = Vec3::Zero();  // where it comes to rest, exactly
  int count_ = 0;
  bool ends_at_rest_ = true;
};

class TargetPlanner {
 public:
  TargetPlanner() = default;
  /// @pre validate(config) and validate(params) passed
  TargetPlanner(const RobotParams& params, const TargetPlannerConfig& config);

  /// Holding at `ready_m`: the plan in force rests there from `origin_tick` on,
  /// the motion clock's 0.
  void begin(const Vec3& ready_m, std::uint64_t origin_tick);

  /// Plans `target`, decided at `tick` (the plan would take over at tick + 1).
  /// kNone: accepted, the candidate is now the plan in force; otherwise the
  /// reason, and the plan in force is untouched (last_error() has the details
  /// of a failed validation).
  TargetRejection plan(const TargetRequest& target, std::uint64_t tick);

  const TargetPlan& in_force() const { return plans_[static_cast<std::size_t>(in_force_)]; }
  /// The tick at which the plan in force has its time 0.
  std::uint64_t in_force_start_tick() const { return start_tick_[static_cast<std::size_t>(in_force_)]; }
  /// The motion clock at `tick` [s] (0 before the origin).
  double motion_time_s(std::uint64_t tick) const;
  /// The desired state of the plan in force at `tick`.
  CartesianSample desired_at(std::uint64_t tick) const;
  const Error& last_error() const { return last_error_; }
  const Vec3& ready() const { return ready_; }
  const TargetPlannerConfig& config() const { return config_; }

 private:
  TargetRejection check_request(const TargetRequest& target, std::uint64_t tick) const;
  TargetRejection check_peaks(const PolySegment& piece, int segment);
  /// The duration of the shortest way back to rest at the ready point from
  /// `from` within the speed and acceleration limits (a bounded search).
  Result<double> shortest_back_s(const BoundaryState& from) const;
  bool within_limits(const PolySegment& piece, double spacing_s) const;
  /// The spacing of the speed and acceleration checks of a piece of `duration_s`:
  /// config().check_spacing_s, finer for a short piece (64 samples at least).
  double check_spacing(double duration_s) const;
  /// validate_path() of one piece, in the candidate's buffer; `segment` names it in last_error().
  TargetRejection validate_piece(const PolySegment& piece, int segment);
  TargetRejection reject(TargetRejection reason, const char* what, double value, double limit, int segment);

  DeltaKinematics kin_{RobotParams{}};
  TargetPlannerConfig config_{};
  double period_s_ = 1e-3;
  Vec3 ready_ = Vec3::Zero();
  std::uint64_t origin_tick_ = 0;
  std::array<TargetPlan, 2> plans_{};
  std::array<std::uint64_t, 2> start_tick_{};
  int in_force_ = 0;
  Error last_error_{};
};

/// The rejection a validation error stands for.
TargetRejection rejection_of(const Error& e);

}  // namespace robotenis
