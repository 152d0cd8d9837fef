// A stop along the path being flown: a time scaling tau(t) of the path, whose
// rate d tau / dt falls from 1 to 0 so that the speed along the path falls by
// `decel` every second (or faster, where the path itself slows down) to rest.
// The desired position stays on the path, the velocity is continuous and never
// grows, and the stop ends within
//
//   distance <= v0^2 / (2 decel),   time <= v0 / decel + one period
//
// from a speed v0 (4 m/s at 50 m/s^2: 160 mm, 81 ms). The scaled acceleration
// is the general p'' tau_dot^2 + p' tau_ddot, right on curved paths as well
// (on the project's straight segments it lies along the velocity).
#pragma once

#include "trajectory/trajectory.hpp"

namespace robotenis {

class PathStop {
 public:
  PathStop() = default;
  /// decel > 0 [m/s^2]; period and lead (the feed-forward instant ahead) in s.
  PathStop(double decel_m_s2, double period_s, double lead_s) : decel_(decel_m_s2), period_(period_s), lead_(lead_s) {}

  /// Starts the stop on the tick whose path time (at full rate) is `tau_s`;
  /// `speed_m_s` is the speed of the previous tick's desired sample.
  void begin(double tau_s, double speed_m_s);

  struct Samples {
    CartesianSample now;   // at this tick's instant
    CartesianSample lead;  // at the lead instant
  };
  /// This tick's samples, from `path(tau)` (any callable returning the path's
  /// CartesianSample at full rate); then advances the path time by one tick.
  /// Three evaluations of the path: now, at the lead instant, mid-tick.
  template <typename PathAt>
  Samples step(const PathAt& path) {
    const double cap = next_cap(speed_, period_);
    double rate = 0.0;
    Samples out;
    out.now = scale(path(tau_), cap, rate);
    speed_ = out.now.v_m_s.norm();
    double lead_rate = 0.0;
    out.lead = scale(path(tau_ + rate * lead_), next_cap(speed_, lead_), lead_rate);
    // The path time advances at the rate of the middle of the tick (midpoint
    // rule): the position moves by the mean of this tick's speed and the next.
    const double half = 0.5 * period_;
    double mid_rate = 0.0;
    (void)scale(path(tau_ + rate * half), next_cap(speed_, half), mid_rate);  // only the rate is wanted
    tau_now_ = tau_;
    tau_ += mid_rate * period_;
    at_rest_ = cap == 0.0;
    return out;
  }

  /// The path time of the last step's sample.
  double path_time_s() const { return tau_now_; }
  /// The speed of the last step's sample.
  double speed_m_s() const { return speed_; }
  /// True once the stop has come to rest (and stays so).
  bool at_rest() const { return at_rest_; }

  /// `raw` slowed to at most `cap` [m/s]: the rate d tau / dt in `rate`.
  CartesianSample scale(const CartesianSample& raw, double cap, double& rate) const;

 private:
  double next_cap(double speed, double dt) const {
    const double c = speed - decel_ * dt;
    return c > 0.0 ? c : 0.0;
  }

  double decel_ = 1.0;
  double period_ = 0.0;
  double lead_ = 0.0;
  double tau_ = 0.0;
  double tau_now_ = 0.0;
  double speed_ = 0.0;
  bool at_rest_ = false;
};

}  // namespace robotenis

namespace robotenis {

/// A stop re-anchored at the measured state: from p0 moving at speed v0 along
/// `dir` (a unit vector), a straight line decelerating at `decel` to rest at
/// p0 + dir v0^2 / (2 decel), then at rest there. For a stop that cannot
/// follow the path (the arms are not where the path is).
struct StopRamp {
  Vec3 p0_m = Vec3::Zero();
  Vec3 dir = Vec3::Zero();
  double v0_m_s = 0.0;
  double decel_m_s2 = 1.0;

  double duration_s() const { return v0_m_s / decel_m_s2; }
  Vec3 end_m() const { return p0_m + dir * (0.5 * v0_m_s * duration_s()); }
  /// The sample `t_s` after the anchor (at rest at the end once past it).
  CartesianSample at(double t_s) const;
};

}  // namespace robotenis
