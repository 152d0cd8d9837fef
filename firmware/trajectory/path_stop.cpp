#include "trajectory/path_stop.hpp"

namespace robotenis {

void PathStop::begin(double tau_s, double speed_m_s) {
  tau_ = tau_s;
  tau_now_ = tau_s;
  speed_ = speed_m_s > 0.0 ? speed_m_s : 0.0;
  at_rest_ = false;
}

CartesianSample PathStop::scale(const CartesianSample& raw, double cap, double& rate) const {
  CartesianSample out;
  out.p_m = raw.p_m;
  if (!(cap > 0.0)) {
    rate = 0.0;  // at rest where the path stands now
    return out;
  }
  const double speed = raw.v_m_s.norm();
  if (speed <= cap) {
    rate = 1.0;  // the path is slower than the stop here: fly it as it is
    return raw;
  }
  // Slowed to the cap: p(tau(t)) with rate = d tau / dt, whose speed along
  // the path |p'| rate falls at `decel`:
  //   v = p' rate,   a = p'' rate^2 + p' tau_ddot,
  //   tau_ddot = -(decel + (t . p'') rate^2) / |p'|   (t = p' / |p'|),
  // i.e. a = (p'' - t (t . p'')) rate^2 - decel t: the path's curvature
  // at the slowed speed, and the deceleration along it. (On a straight
  // segment p'' is along t and only -decel t remains.)
  rate = cap / speed;
  const Vec3 along = raw.v_m_s / speed;
  const Vec3 normal = raw.a_m_s2 - along * along.dot(raw.a_m_s2);
  out.v_m_s = along * cap;
  out.a_m_s2 = normal * (rate * rate) - along * decel_;
  return out;
}

}  // namespace robotenis

namespace robotenis {

CartesianSample StopRamp::at(double t_s) const {
  CartesianSample s;
  const double t = t_s < 0.0 ? 0.0 : (t_s > duration_s() ? duration_s() : t_s);
  s.p_m = p0_m + dir * (v0_m_s * t - 0.5 * decel_m_s2 * t * t);
  if (t_s < duration_s()) {
    s.v_m_s = dir * (v0_m_s - decel_m_s2 * t);
    s.a_m_s2 = dir * -decel_m_s2;
  }
  return s;
}

}  // namespace robotenis
