#include "game/hit_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace robotenis::game {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// A bounce this close after a start assumed past the bounce is that bounce, seen late by the estimate. [s]
constexpr double kBounceSlack_s = 0.020;
/// A remembered bounce older than this belongs to an earlier serve. [s]
constexpr double kBounceMemory_s = 1.0;
constexpr int kRootIterations = 40;
/// fly_until's bisection: at most this many halvings, to this width. [s]
constexpr int kBisectionLimit = 60;
constexpr double kBisectionWidth_s = 1e-9;
/// Bounds of the configuration: horizons [s], samples of a horizon, iterations, Jacobian increment [m/s].
constexpr double kMaxHorizon_s = 10.0;
constexpr double kMaxStepsPerHorizon = 10000.0;
constexpr int kMaxIterations = 100;
constexpr double kMaxJacobianStep_m_s = 0.1;
/// Halvings of a Gauss-Newton step that does not bring the landing nearer.
constexpr int kHalvings = 6;

bool finite(const Vec3& v) { return v.allFinite(); }
bool finite(const BallState& s) { return s.p.allFinite() && s.v.allFinite() && s.w.allFinite(); }

/// The cubic through (p0, v0) at u = 0 and (p1, v1) at u = 1, over a step of h.
Vec3 hermite(const BallState& a, const BallState& b, double h, double u) {
  const double u2 = u * u;
  const double u3 = u2 * u;
  return (2.0 * u3 - 3.0 * u2 + 1.0) * a.p + (u3 - 2.0 * u2 + u) * h * a.v + (-2.0 * u3 + 3.0 * u2) * b.p +
         (u3 - u2) * h * b.v;
}

/// The u in [0, 1] where f(hermite(u)) changes sign, f(u = 0) and f(u = 1) of opposite signs (bisection).
template <class F>
double hermite_root(const BallState& a, const BallState& b, double h, F&& f) {
  double lo = 0.0;
  double hi = 1.0;
  const bool lo_positive = f(a.p) >= 0.0;
  for (int i = 0; i < kRootIterations; ++i) {
    const double mid = 0.5 * (lo + hi);
    if ((f(hermite(a, b, h, mid)) >= 0.0) == lo_positive) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

Error error(Status code, const char* what, double value, double limit) {
  Error e;
  e.code = code;
  e.what = what;
  e.value = value;
  e.limit = limit;
  return e;
}

/// flight_step calls of one bounce in fly_over_table over a step of h: the
/// bisection to 1e-9 s, the step to the contact, the rest of the step.
int bounce_cost(double h) {
  int n = 0;
  for (double width = h; n < kBisectionLimit && width > kBisectionWidth_s; width *= 0.5) ++n;
  return n + 2;
}

}  // namespace

const char* to_string(HitRefusal r) {
  switch (r) {
    case HitRefusal::kNone: return "";
    case HitRefusal::kNotConfigured: return "not configured";
    case HitRefusal::kInvalidBall: return "ball state not finite";
    case HitRefusal::kNoBounce: return "no bounce on the robot's half";
    case HitRefusal::kNoReachablePoint: return "no reachable point";
    case HitRefusal::kNoLanding: return "return does not land";
    case HitRefusal::kNotConverged: return "not converged";
    case HitRefusal::kSingular: return "landing independent of the paddle velocity";
    case HitRefusal::kTooFast: return "paddle too fast";
    case HitRefusal::kNet: return "net not cleared";
  }
  return "unknown";
}

Result<void> HitPlannerConfig::validate() const {
  const auto bad = [](const char* what, double value) { return error(Status::kInvalidArgument, what, value, 0.0); };
  if (!std::isfinite(workspace_margin_m) || workspace_margin_m < 0.0) {
    return bad("workspace_margin_m", workspace_margin_m);
  }
  if (!std::isfinite(lead_s) || lead_s < 0.0) return bad("lead_s", lead_s);
  if (!finite(ready_B)) return bad("ready_B", ready_B.x() + ready_B.y() + ready_B.z());
  if (!std::isfinite(hit_plane_offset_m)) return bad("hit_plane_offset_m", hit_plane_offset_m);
  if (!std::isfinite(horizon_s) || horizon_s <= 0.0 || horizon_s > kMaxHorizon_s) return bad("horizon_s", horizon_s);
  if (!std::isfinite(incoming_step_s) || incoming_step_s <= 0.0 || incoming_step_s > horizon_s ||
      horizon_s / incoming_step_s > kMaxStepsPerHorizon) {
    return bad("incoming_step_s", incoming_step_s);
  }
  if (!std::isfinite(return_horizon_s) || return_horizon_s <= 0.0 || return_horizon_s > kMaxHorizon_s) {
    return bad("return_horizon_s", return_horizon_s);
  }
  if (!std::isfinite(return_step_s) || return_step_s <= 0.0 || return_step_s > return_horizon_s ||
      return_horizon_s / return_step_s > kMaxStepsPerHorizon) {
    return bad("return_step_s", return_step_s);
  }
  if (!(std::isfinite(approach_accel_m_s2) && approach_accel_m_s2 >= 0.0)) {
    return bad("approach_accel_m_s2", approach_accel_m_s2);
  }
  if (!(std::isfinite(aim_follow_y) && aim_follow_y >= 0.0 && aim_follow_y <= 1.0)) {
    return bad("aim_follow_y", aim_follow_y);
  }
  if (!std::isfinite(max_paddle_speed_m_s) || max_paddle_speed_m_s <= 0.0) {
    return bad("max_paddle_speed_m_s", max_paddle_speed_m_s);
  }
  if (!std::isfinite(min_net_clearance_m)) return bad("min_net_clearance_m", min_net_clearance_m);
  if (!std::isfinite(landing_tolerance_m) || landing_tolerance_m <= 0.0) {
    return bad("landing_tolerance_m", landing_tolerance_m);
  }
  if (!std::isfinite(velocity_tolerance_m_s) || velocity_tolerance_m_s <= 0.0) {
    return bad("velocity_tolerance_m_s", velocity_tolerance_m_s);
  }
  if (max_iterations < 1 || max_iterations > kMaxIterations) return bad("max_iterations", max_iterations);
  if (!std::isfinite(jacobian_step_m_s) || jacobian_step_m_s <= 0.0 || jacobian_step_m_s > kMaxJacobianStep_m_s) {
    return bad("jacobian_step_m_s", jacobian_step_m_s);
  }
  return {};
}

TargetRequest make_target(const HitPlan& plan, std::uint32_t id, double t_arrive_motion_s) {
  TargetRequest r;
  r.id = id;
  r.p_m = plan.platform_B;
  r.t_arrive_s = t_arrive_motion_s;
  r.v_m_s = plan.platform_velocity_B;
  return r;
}

Result<void> HitPlanner::configure(const GameScene& scene, const Vec3& workspace_min_B, const Vec3& workspace_max_B,
                                   const HitPlannerConfig& config) {
  configured_ = false;
  reset();
  ROBOTENIS_TRY(config.validate());
  if (!finite(workspace_min_B) || !finite(workspace_max_B)) {
    return error(Status::kInvalidArgument, "workspace box not finite", 0.0, 0.0);
  }
  const double r = scene.ball.radius_m;
  if (!std::isfinite(r) || r <= 0.0) return error(Status::kInvalidArgument, "ball radius", r, 0.0);
  const Vec3 lo_B = workspace_min_B + Vec3::Constant(config.workspace_margin_m) + scene.paddle.offset_B;
  const Vec3 hi_B = workspace_max_B - Vec3::Constant(config.workspace_margin_m) + scene.paddle.offset_B;
  for (int i = 0; i < 3; ++i) {
    if (!(lo_B[i] < hi_B[i])) {
      return error(Status::kInvalidArgument, "workspace box empty after the margin", hi_B[i] - lo_B[i], 0.0);
    }
  }
  const Vec3 n_T = FrameParams::vector_to_table(scene.paddle.normal_B);
  if (!finite(n_T) || n_T.norm() < 1e-9) {
    return error(Status::kInvalidArgument, "paddle normal", n_T.norm(), 0.0);
  }
  const Vec3 a = scene.frames.point_to_table(lo_B);
  const Vec3 b = scene.frames.point_to_table(hi_B);
  normal_T_ = n_T.normalized();
  ball_lo_ = a.cwiseMin(b) + r * normal_T_;
  ball_hi_ = a.cwiseMax(b) + r * normal_T_;
  const Vec3& aim = scene.aim_T;
  if (!finite(aim) || !(aim.x() > 0.0) || aim.x() > 0.5 * scene.table.length_m ||
      std::fabs(aim.y()) > 0.5 * scene.table.width_m) {
    return error(Status::kInvalidArgument, "aim point not on the opponent's half", aim.x(), 0.0);
  }
  x_pref_ = scene.frames.point_to_table(config.ready_B + scene.paddle.offset_B).x() + r * normal_T_.x() +
            config.hit_plane_offset_m;
  if (x_pref_ < ball_lo_.x() || x_pref_ > ball_hi_.x()) {
    return error(Status::kInvalidArgument, "hit plane outside the reach", x_pref_, ball_lo_.x());
  }
  scene_ = scene;
  config_ = config;
  bounce_cost_ = bounce_cost(config.incoming_step_s);
  configured_ = true;
  return {};
}

void HitPlanner::reset() {
  have_last_ = false;
  last_v_ = Vec3::Zero();
  have_bounce_ = false;
  last_bounce_s_ = 0.0;
  refusal_ = HitRefusal::kNone;
  n_ = 0;
}

Error HitPlanner::refuse(HitRefusal why, Status code, const char* what, double value, double limit) {
  refusal_ = why;
  return error(code, what, value, limit);
}

Result<HitPlan> HitPlanner::plan(const BallState& ball, double t_s) {
  const bool remembered =
      have_bounce_ && last_bounce_s_ <= t_s + kBounceSlack_s && last_bounce_s_ >= t_s - kBounceMemory_s;
  return plan_impl(ball, t_s, remembered, remembered ? last_bounce_s_ : 0.0);
}

Result<HitPlan> HitPlanner::plan(const BallState& ball, double t_s, bool bounced, double t_bounce_s) {
  return plan_impl(ball, t_s, bounced, t_bounce_s);
}

void HitPlanner::push(double t_s, const BallState& s) {
  if (n_ >= kHitPlannerSamples) return;
  t_[static_cast<std::size_t>(n_)] = t_s;
  s_[static_cast<std::size_t>(n_)] = s;
  ++n_;
}

bool HitPlanner::sample_path(const BallState& ball, double t_s, bool bounced, double& t_bounce_s, int& steps) {
  n_ = 0;
  const double h = config_.incoming_step_s;
  const int max_steps = static_cast<int>(std::ceil(config_.horizon_s / h));
  BallState s = ball;
  double t = t_s;
  // A start taken as past the bounce may still meet it, within twice
  // kBounceSlack_s (plan() assumes a bounce up to kBounceSlack_s ahead): that
  // is the bounce, the estimate lagging it. Any later bounce is the next one.
  bool may_meet_it = bounced && t_bounce_s >= t_s - kBounceSlack_s;
  if (bounced) push(t, s);
  for (int k = 0; k < max_steps && n_ < kHitPlannerSamples; ++k) {
    int bounces = 0;
    double tb = 0.0;
    const BallState next = fly_over_table(scene_, s, h, h, &bounces, &tb);
    steps += 1 + bounces * bounce_cost_;
    if (bounces > 0) {
      if (bounced && !(may_meet_it && t + tb - t_s <= 2.0 * kBounceSlack_s)) break;  // the next bounce ends the path
      may_meet_it = false;
      if (next.p.x() < 0.0) {
        bounced = true;
        t_bounce_s = t + tb;
        n_ = 0;  // the samples start after the bounce
      }
    }
    s = next;
    t += h;
    if (!bounced) {
      if (s.p.z() < 0.0) break;  // past the table without a bounce
      continue;
    }
    push(t, s);
    if (may_meet_it && t - t_s > 2.0 * kBounceSlack_s) may_meet_it = false;
    if (may_meet_it) continue;                           // a ball about to bounce is low: not yet below the reach
    if (s.p.x() < ball_lo_.x() && s.v.x() < 0.0) break;  // past the reach
    if (s.p.z() < ball_lo_.z() && s.v.z() < 0.0) break;  // fallen below it
  }
  return bounced;
}

int HitPlanner::stretches(double t_min_s, std::array<double, kHitPlannerStretches>& from,
                          std::array<double, kHitPlannerStretches>& to) const {
  const Vec3 lo = ball_lo_ + room_;
  const Vec3 hi = ball_hi_ - room_;
  const auto margin = [&lo, &hi](const Vec3& p) {
    const Vec3 in = (p - lo).cwiseMin(hi - p);
    return in.minCoeff();
  };
  int count = 0;
  double start = 0.0;
  bool inside = false;
  const auto close = [&](double end) {
    const double a = start > t_min_s ? start : t_min_s;
    if (a <= end && count < kHitPlannerStretches) {
      from[static_cast<std::size_t>(count)] = a;
      to[static_cast<std::size_t>(count)] = end;
      ++count;
    }
  };
  for (int k = 0; k < n_; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    const bool in = margin(s_[ku].p) >= 0.0;
    if (k == 0) {
      inside = in;
      start = t_[0];
      continue;
    }
    if (in != inside) {
      const double h = t_[ku] - t_[ku - 1];
      const double tc = t_[ku - 1] + hermite_root(s_[ku - 1], s_[ku], h, margin) * h;
      if (in) {
        start = tc;
      } else {
        close(tc);
      }
      inside = in;
    }
  }
  if (n_ > 0 && inside) close(t_[static_cast<std::size_t>(n_ - 1)]);
  return count;
}

double HitPlanner::plane_crossing() const {
  if (s_[0].p.x() <= x_pref_) return -kInf;
  const auto gap = [this](const Vec3& p) { return p.x() - x_pref_; };
  for (int k = 1; k < n_; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    if (s_[ku].p.x() <= x_pref_) {
      const double h = t_[ku] - t_[ku - 1];
      return t_[ku - 1] + hermite_root(s_[ku - 1], s_[ku], h, gap) * h;
    }
  }
  return kInf;
}

bool HitPlanner::choose_hit(double t_min_s, double& t_hit_s) const {
  std::array<double, kHitPlannerStretches> from{};
  std::array<double, kHitPlannerStretches> to{};
  const int count = stretches(t_min_s, from, to);
  if (count == 0) return false;
  const double t_star = plane_crossing();
  if (t_star == kInf) {
    t_hit_s = to[static_cast<std::size_t>(count - 1)];
    return true;
  }
  if (t_star == -kInf) {
    t_hit_s = from[0];
    return true;
  }
  double best = kInf;
  for (int i = 0; i < count; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    const double c = t_star < from[iu] ? from[iu] : (t_star > to[iu] ? to[iu] : t_star);
    const double d = std::fabs(c - t_star);
    if (d < best) {
      best = d;
      t_hit_s = c;
    }
  }
  return true;
}

BallState HitPlanner::state_at(double t_s, int& steps) const {
  int k = 0;
  while (k + 1 < n_ && t_[static_cast<std::size_t>(k) + 1] <= t_s) ++k;
  const auto ku = static_cast<std::size_t>(k);
  const double dt = t_s - t_[ku];
  if (!(dt > 0.0)) return s_[ku];
  ++steps;
  return flight_step(scene_.ball, s_[ku], dt);
}

HitPlanner::Landing HitPlanner::fly_return(const BallState& after, int& steps) const {
  Landing l;
  const double h = config_.return_step_s;
  const double r = scene_.ball.radius_m;
  const int max_steps = static_cast<int>(std::ceil(config_.return_horizon_s / h));
  BallState s = after;
  double t = 0.0;
  const auto net_gap = [](const Vec3& p) { return p.x(); };
  const auto floor_gap = [r](const Vec3& p) { return p.z() - r; };
  for (int k = 0; k < max_steps; ++k) {
    const BallState next = flight_step(scene_.ball, s, h);
    ++steps;
    if (!l.crossed_net && s.p.x() < 0.0 && next.p.x() >= 0.0) {
      const double u = hermite_root(s, next, h, net_gap);
      l.clearance_m = hermite(s, next, h, u).z() - (scene_.table.net_height_m + r);
      l.crossed_net = true;
    }
    if (s.p.z() > r && next.p.z() <= r) {
      const double u = hermite_root(s, next, h, floor_gap);
      l.p = hermite(s, next, h, u);
      l.t_s = t + u * h;
      l.landed = true;
      return l;
    }
    s = next;
    t += h;
  }
  return l;
}

bool HitPlanner::landing_xy(const BallState& at_hit, const Vec3& v, Eigen::Vector2d& xy, Landing* full,
                            int& steps) const {
  const ContactOutcome c = contact(scene_.ball, at_hit, normal_T_, v, scene_.paddle.contact);
  if (!(c.normal_impulse_Ns > 0.0)) return false;  // the paddle moving away from the ball: no contact
  const Landing l = fly_return(c.out, steps);
  if (!l.landed) return false;
  xy = l.p.head<2>();
  if (full != nullptr) *full = l;
  return true;
}

Eigen::Vector2d HitPlanner::aim_for(const BallState& at_hit) const {
  constexpr double kSideRoom_m = 0.1;
  const double half = 0.5 * scene_.table.width_m - kSideRoom_m;
  const double y = scene_.aim_T.y() + config_.aim_follow_y * (at_hit.p.y() - scene_.aim_T.y());
  return {scene_.aim_T.x(), std::clamp(y, -half, half)};
}

HitPlanner::Solve HitPlanner::solve(const BallState& at_hit, Vec3& v, Eigen::Vector2d& g, Landing& landing,
                                    int& iterations, int& steps) const {
  const Eigen::Vector2d aim = aim_for(at_hit);
  const double d = config_.jacobian_step_m_s;
  if (!landing_xy(at_hit, v, g, &landing, steps)) return Solve::kNoLanding;
  double step_norm = kInf;
  for (int it = 0;; ++it) {
    const Eigen::Vector2d res = g - aim;
    if (res.norm() <= config_.landing_tolerance_m && step_norm <= config_.velocity_tolerance_m_s) {
      return Solve::kConverged;
    }
    if (it >= config_.max_iterations) return Solve::kNotConverged;
    ++iterations;
    Eigen::Matrix<double, 2, 3> jac;
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector2d gj;
      if (!landing_xy(at_hit, v + d * Vec3::Unit(j), gj, nullptr, steps)) return Solve::kNoLanding;
      jac.col(j) = (gj - g) / d;
    }
    const Eigen::Matrix2d a = jac * jac.transpose();
    const double scale = a.trace();
    if (!(std::fabs(a.determinant()) > 1e-9 * scale * scale)) return Solve::kSingular;
    // The smallest v with jac (v - v_k) = -res: v = jac^T (jac jac^T)^-1 (jac v_k - res).
    Vec3 dv = Vec3(jac.transpose() * a.inverse() * (jac * v - res)) - v;
    // A step whose return does not land, or lands further from the aim (beyond
    // the tolerance), is halved, a bounded number of times.
    const double before = res.norm();
    bool accepted = false;
    Eigen::Vector2d g_try;
    Landing l_try;
    for (int halving = 0; halving < kHalvings && !accepted; ++halving) {
      if (landing_xy(at_hit, v + dv, g_try, &l_try, steps)) {
        const double after = (g_try - aim).norm();
        accepted = after < before || after <= config_.landing_tolerance_m;
      }
      if (!accepted) dv *= 0.5;
    }
    if (!accepted) return Solve::kNotConverged;
    v += dv;
    g = g_try;
    landing = l_try;
    step_norm = dv.norm();
  }
}

Error HitPlanner::solve_error(Solve solved, const Eigen::Vector2d& miss) {
  switch (solved) {
    case Solve::kNoLanding:
      return refuse(HitRefusal::kNoLanding, Status::kTimeout, "return does not land", 0.0, config_.return_horizon_s);
    case Solve::kSingular:
      return refuse(HitRefusal::kSingular, Status::kNearSingular, "landing independent of the paddle velocity", 0.0,
                    0.0);
    case Solve::kNotConverged:
    case Solve::kConverged: break;
  }
  return refuse(HitRefusal::kNotConverged, Status::kTimeout, "landing not converged", miss.norm(),
                config_.landing_tolerance_m);
}

HitPlan HitPlanner::fill(double t_hit_s, const BallState& at_hit, const Vec3& v, const Landing& landing,
                         double t_bounce_s) const {
  HitPlan plan;
  plan.t_hit_s = t_hit_s;
  plan.ball_at_hit = at_hit;
  plan.ball_after_hit = contact(scene_.ball, at_hit, normal_T_, v, scene_.paddle.contact).out;
  plan.paddle_centre_T = at_hit.p - scene_.ball.radius_m * normal_T_;
  plan.paddle_velocity_T = v;
  plan.platform_B = scene_.frames.point_to_base(plan.paddle_centre_T) - scene_.paddle.offset_B;
  plan.platform_velocity_B = FrameParams::vector_to_base(v);
  plan.landing_T = landing.p;
  plan.t_landing_s = t_hit_s + landing.t_s;
  plan.net_clearance_m = landing.clearance_m;
  plan.t_bounce_s = t_bounce_s;
  return plan;
}

Result<HitPlan> HitPlanner::plan_impl(const BallState& ball, double t_s, bool bounced, double t_bounce_s) {
  refusal_ = HitRefusal::kNone;
  if (!configured_) return refuse(HitRefusal::kNotConfigured, Status::kNotReady, "hit planner not configured", 0, 0);
  if (!finite(ball) || !std::isfinite(t_s) || (bounced && !std::isfinite(t_bounce_s))) {
    return refuse(HitRefusal::kInvalidBall, Status::kInvalidArgument, "ball state not finite", t_s, 0.0);
  }
  int steps = 0;
  double t_bounce = t_bounce_s;
  if (!sample_path(ball, t_s, bounced, t_bounce, steps)) {
    return refuse(HitRefusal::kNoBounce, Status::kOutsideWorkspace, "no bounce on the robot's half", t_s,
                  config_.horizon_s);
  }
  have_bounce_ = true;
  last_bounce_s_ = t_bounce;
  // Room for the paddle's approach to the hit and its follow-through, from the last plan's velocity:
  // each axis |v_i| |v| / (2 a), the distance to reach v_i from rest along v at the acceleration a.
  room_ = Vec3::Zero();
  if (have_last_ && config_.approach_accel_m_s2 > 0.0) {
    room_ = last_v_.cwiseAbs() * (last_v_.norm() / (2.0 * config_.approach_accel_m_s2));
  }
  double t_hit = 0.0;
  if (!choose_hit(t_s + config_.lead_s, t_hit)) {
    return refuse(HitRefusal::kNoReachablePoint, Status::kOutsideWorkspace, "no reachable point", t_s,
                  t_s + config_.lead_s);
  }
  const BallState at_hit = state_at(t_hit, steps);

  // Gauss-Newton on the landing, with the minimum-norm step (the smallest |v_p|):
  // from the last plan's v_p, and once more from the paddle at rest if that fails.
  Vec3 v = Vec3::Zero();
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  Landing landing;
  int iterations = 0;
  Solve solved = Solve::kNoLanding;
  if (have_last_) {
    v = last_v_;
    solved = solve(at_hit, v, g, landing, iterations, steps);
  }
  if (solved != Solve::kConverged && solved != Solve::kSingular) {
    v = Vec3::Zero();
    solved = solve(at_hit, v, g, landing, iterations, steps);
  }
  if (solved != Solve::kConverged) return solve_error(solved, g - aim_for(at_hit));
  if (v.norm() > config_.max_paddle_speed_m_s) {
    return refuse(HitRefusal::kTooFast, Status::kDriveLimit, "paddle speed [m/s]", v.norm(),
                  config_.max_paddle_speed_m_s);
  }
  if (!landing.crossed_net || landing.clearance_m < config_.min_net_clearance_m) {
    return refuse(HitRefusal::kNet, Status::kOutsideWorkspace, "net clearance [m]", landing.clearance_m,
                  config_.min_net_clearance_m);
  }
  have_last_ = true;
  last_v_ = v;

  HitPlan plan = fill(t_hit, at_hit, v, landing, t_bounce);
  plan.iterations = iterations;
  plan.flight_steps = steps;
  return plan;
}

}  // namespace robotenis::game
