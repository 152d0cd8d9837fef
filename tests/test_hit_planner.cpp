// The hit planner, checked against the ball's flight model flown finely
// (0.1 ms steps, fly_over_table and fly_until of ball.hpp) from the same ball
// state: the planned paddle velocity, applied through contact() at the planned
// hit, must put the return on the aim point over the net; the hit must lie in
// the reachable box after the bounce; the box itself against its closed form
// from the workspace, the margin and the paddle's offset; the smallest-|v_p|
// rule against the landing's finite-difference Jacobian of the fine flight.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "game/ball.hpp"
#include "game/hit_planner.hpp"
#include "game/scene.hpp"
#include "support/alloc_counter.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::Status;
using robotenis::TargetRequest;
using robotenis::Vec3;
using robotenis::game::BallState;
using robotenis::game::contact;
using robotenis::game::fly_over_table;
using robotenis::game::fly_until;
using robotenis::game::FrameParams;
using robotenis::game::GameScene;
using robotenis::game::HitPlan;
using robotenis::game::HitPlanner;
using robotenis::game::HitPlannerConfig;
using robotenis::game::HitRefusal;
using robotenis::game::make_target;

#define STATUS_EQUAL(expected, actual) LONGS_EQUAL(static_cast<int>(expected), static_cast<int>(actual))

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFine = 1e-4;  // the truth's step [s]
const Vec3 kWorkspaceMin(-0.30, -0.30, 0.60);
const Vec3 kWorkspaceMax(0.30, 0.30, 0.90);

struct Serve {
  double y0;        // launch Y (X = 1.6, Z = 0.25)
  double xb, yb;    // the bounce point aimed at
  double t_bounce;  // the flight time to it
  double spin_y_rps, spin_z_rps;
};

// Where and when the ball from `s` first comes down to Z = radius (fine steps).
Vec3 touchdown(const GameScene& scene, const BallState& s, double& t) {
  BallState x = s;
  bool hit = false;
  const double r = scene.ball.radius_m;
  t = fly_until(
      scene.ball, x, 2.0, 5e-4, [r](const BallState& b) { return b.p.z() - r; }, hit);
  return x.p;
}

// The launch state of a serve: the ballistic guess corrected by Newton steps
// (finite differences) on the touchdown's X, Y and time.
BallState launch(const GameScene& scene, const Serve& sv) {
  BallState s;
  s.p = Vec3(1.6, sv.y0, 0.25);
  s.w = Vec3(0.0, 2.0 * kPi * sv.spin_y_rps, 2.0 * kPi * sv.spin_z_rps);
  const double T = sv.t_bounce;
  const double dz = scene.ball.radius_m - s.p.z();
  s.v = Vec3((sv.xb - s.p.x()) / T, (sv.yb - s.p.y()) / T, (dz + 0.5 * scene.ball.gravity_mps2 * T * T) / T);
  const Vec3 goal(sv.xb, sv.yb, T);
  for (int it = 0; it < 6; ++it) {
    double t = 0.0;
    const Vec3 p = touchdown(scene, s, t);
    const Vec3 f(p.x(), p.y(), t);
    Eigen::Matrix3d jac;
    for (int j = 0; j < 3; ++j) {
      BallState d = s;
      d.v[j] += 1e-4;
      double tj = 0.0;
      const Vec3 pj = touchdown(scene, d, tj);
      jac.col(j) = (Vec3(pj.x(), pj.y(), tj) - f) / 1e-4;
    }
    s.v += jac.inverse() * (goal - f);
  }
  return s;
}

struct Truth {
  BallState at_hit;
  double t_bounce = -1.0;  // from the start
  int bounces_before_hit = 0;
  Vec3 landing = Vec3::Zero();
  double clearance = -1.0;
};

// The plan applied to the truth: the ball flown finely from (s, t_s) to the hit,
// the contact with the planned paddle velocity, the return flown finely.
Truth fly_truth(const GameScene& scene, const BallState& s, double t_s, const HitPlan& plan) {
  Truth tr;
  tr.at_hit = fly_over_table(scene, s, plan.t_hit_s - t_s, kFine, &tr.bounces_before_hit, &tr.t_bounce);
  const Vec3 n = FrameParams::vector_to_table(scene.paddle.normal_B);
  BallState x = contact(scene.ball, tr.at_hit, n, plan.paddle_velocity_T, scene.paddle.contact).out;
  bool hit = false;
  (void)fly_until(
      scene.ball, x, 2.0, kFine, [](const BallState& b) { return -b.p.x(); }, hit);
  if (hit) tr.clearance = x.p.z() - (scene.table.net_height_m + scene.ball.radius_m);
  const double r = scene.ball.radius_m;
  (void)fly_until(
      scene.ball, x, 2.0, kFine, [r](const BallState& b) { return b.p.z() - r; }, hit);
  tr.landing = x.p;
  return tr;
}

double landing_error(const GameScene& scene, const Truth& tr) { return (tr.landing - scene.aim_T).head<2>().norm(); }

// Serves over the robot's half (SPEC 10's ranges), with top, back and side spin.
const Serve kServes[] = {
    {0.00, -0.70, 0.00, 0.45, 0.0, 0.0},     {0.10, -0.60, -0.10, 0.40, 10.0, 5.0},
    {-0.10, -0.80, 0.15, 0.50, -20.0, -5.0}, {0.15, -0.50, 0.20, 0.35, 10.0, 10.0},
    {-0.15, -0.90, -0.20, 0.55, -30.0, 0.0}, {0.05, -0.65, 0.05, 0.48, 30.0, -10.0},
    {0.00, -0.85, -0.15, 0.38, -10.0, 8.0},  {-0.05, -0.55, 0.10, 0.52, 5.0, 0.0},
};
// Heavy backspin (for the ball coming towards the robot, +Y spin is backspin):
// the fixed 15-degree face sends it down, and the lift needs |v_p| > 3.5 m/s
// when hit at the ready point's plane.
const Serve kBackspin = {0.10, -0.60, -0.10, 0.40, 20.0, 5.0};

/// The planner's geometry and solve tested on their own: the aim point itself (no following of the hit
/// across the table), the reachable box shrunk by 0.02 m and no more (no approach room), no net margin.
HitPlannerConfig math_config() {
  HitPlannerConfig c;
  c.aim_follow_y = 0.0;
  c.workspace_margin_m = 0.02;
  c.min_net_clearance_m = 0.0;
  c.approach_accel_m_s2 = 0.0;
  return c;
}

void configure(HitPlanner& planner, const GameScene& scene, const HitPlannerConfig& config = math_config()) {
  const auto r = planner.configure(scene, kWorkspaceMin, kWorkspaceMax, config);
  CHECK_TRUE(r.ok());
}

bool in_box(const Vec3& p, const Vec3& lo, const Vec3& hi, double tol) {
  return (p.array() >= lo.array() - tol).all() && (p.array() <= hi.array() + tol).all();
}

}  // namespace

TEST_GROUP(HitPlanner) { GameScene scene; };

TEST(HitPlanner, ConfigValidation) {
  CHECK_TRUE(HitPlannerConfig{}.validate().ok());
  HitPlannerConfig c = math_config();
  c.lead_s = -0.01;
  STATUS_EQUAL(Status::kInvalidArgument, c.validate().status());
  c = math_config();
  c.max_iterations = 0;
  STATUS_EQUAL(Status::kInvalidArgument, c.validate().status());
  c = math_config();
  c.return_step_s = 0.0;
  STATUS_EQUAL(Status::kInvalidArgument, c.validate().status());
  c = math_config();
  c.max_paddle_speed_m_s = std::nan("");
  STATUS_EQUAL(Status::kInvalidArgument, c.validate().status());

  HitPlanner planner;
  const auto before = planner.plan(BallState{}, 0.0);
  STATUS_EQUAL(Status::kNotReady, before.status());
  CHECK_TRUE(HitRefusal::kNotConfigured == planner.last_refusal());
  GameScene own_half = scene;
  own_half.aim_T = Vec3(-0.5, 0.0, 0.0);
  STATUS_EQUAL(Status::kInvalidArgument,
               planner.configure(own_half, kWorkspaceMin, kWorkspaceMax, math_config()).status());
  c = math_config();
  c.workspace_margin_m = 0.2;  // wider than half the box's 0.3 m height
  STATUS_EQUAL(Status::kInvalidArgument, planner.configure(scene, kWorkspaceMin, kWorkspaceMax, c).status());
  c = math_config();
  c.hit_plane_offset_m = 0.5;
  STATUS_EQUAL(Status::kInvalidArgument, planner.configure(scene, kWorkspaceMin, kWorkspaceMax, c).status());
}

// The ball centres' box: the workspace (T: X in [-1.75, -1.15], Y in [-0.3, 0.3],
// Z in [0.15, 0.45]) shrunk by 0.02, moved by the paddle offset (+0.08 in X,
// -0.05 in Z in T) and by radius x normal (cos 15, 0, sin 15).
TEST(HitPlanner, ReachableBoxFromTheWorkspace) {
  HitPlanner planner;
  configure(planner, scene);
  const double c15 = std::cos(15.0 * kPi / 180.0);
  const double s15 = std::sin(15.0 * kPi / 180.0);
  const Vec3 rn = 0.020 * Vec3(c15, 0.0, s15);
  const Vec3 lo = Vec3(-1.75 + 0.02 + 0.08, -0.28, 0.15 + 0.02 - 0.05) + rn;
  const Vec3 hi = Vec3(-1.15 - 0.02 + 0.08, 0.28, 0.45 - 0.02 - 0.05) + rn;
  CHECK_TRUE((planner.ball_box_min_T() - lo).norm() < 1e-12);
  CHECK_TRUE((planner.ball_box_max_T() - hi).norm() < 1e-12);
  CHECK_TRUE((planner.normal_T() - Vec3(c15, 0.0, s15)).norm() < 1e-12);
  // The preferred plane: the ball centre's X at the paddle's ready point, (-1.45 + 0.08) + r cos 15, plus 0.20.
  DOUBLES_EQUAL(-1.37 + 0.02 * c15 + 0.20, planner.hit_plane_x_T(), 1e-12);
}

TEST(HitPlanner, ServesAreReturnedOntoTheAimPoint) {
  HitPlanner planner;
  configure(planner, scene);
  const HitPlannerConfig config;
  double worst_landing = 0.0;
  double worst_prediction = 0.0;
  double worst_model_hit = 0.0;
  int worst_iterations = 0;
  int worst_steps = 0;
  double worst_speed = 0.0;
  double least_clearance = 1.0;
  for (const Serve& sv : kServes) {
    planner.reset();  // cold: no warm start
    const BallState s0 = launch(scene, sv);
    const auto r = planner.plan(s0, 0.0);
    if (!r.ok()) {
      std::printf("serve refused: %s (%s %g %g)\n", to_string(planner.last_refusal()), r.error().what, r.error().value,
                  r.error().limit);
      continue;
    }
    CHECK_TRUE(r.ok());
    const HitPlan& p = *r;
    const Truth tr = fly_truth(scene, s0, 0.0, p);
    // After the (one) bounce, lead_s ahead, inside the box.
    CHECK_EQUAL(1, tr.bounces_before_hit);
    CHECK_TRUE(p.t_hit_s > tr.t_bounce);
    DOUBLES_EQUAL(tr.t_bounce, p.t_bounce_s, 1e-6);
    CHECK_TRUE(p.t_hit_s >= config.lead_s);
    CHECK_TRUE(in_box(tr.at_hit.p - 0.02 * planner.normal_T(), planner.ball_box_min_T() - 0.02 * planner.normal_T(),
                      planner.ball_box_max_T() - 0.02 * planner.normal_T(), 1e-6));
    worst_model_hit = std::fmax(worst_model_hit, (tr.at_hit.p - p.ball_at_hit.p).norm());
    // The platform: the paddle centre less the offset, in B, inside the shrunk workspace.
    const Vec3 paddle_again = scene.frames.point_to_table(p.platform_B + scene.paddle.offset_B);
    CHECK_TRUE((paddle_again - p.paddle_centre_T).norm() < 1e-12);
    CHECK_TRUE(in_box(p.platform_B, kWorkspaceMin + Vec3::Constant(0.02), kWorkspaceMax - Vec3::Constant(0.02), 1e-6));
    CHECK_TRUE(
        (p.platform_velocity_B - Vec3(p.paddle_velocity_T.x(), -p.paddle_velocity_T.y(), -p.paddle_velocity_T.z()))
            .norm() < 1e-12);
    // The return: onto the aim point, over the net.
    const double e = landing_error(scene, tr);
    worst_landing = std::fmax(worst_landing, e);
    worst_prediction = std::fmax(worst_prediction, (tr.landing - p.landing_T).head<2>().norm());
    CHECK_TRUE(tr.clearance > 0.0);
    DOUBLES_EQUAL(tr.clearance, p.net_clearance_m, 1e-3);
    least_clearance = std::fmin(least_clearance, tr.clearance);
    worst_iterations = std::max(worst_iterations, p.iterations);
    worst_steps = std::max(worst_steps, p.flight_steps);
    worst_speed = std::fmax(worst_speed, p.paddle_velocity_T.norm());
    std::printf(
        "serve: t_hit %.4f hit (%.3f %.3f %.3f) v_p (%.3f %.3f %.3f) |v_p| %.3f landing err %.2f um "
        "clearance %.3f it %d steps %d\n",
        p.t_hit_s, p.ball_at_hit.p.x(), p.ball_at_hit.p.y(), p.ball_at_hit.p.z(), p.paddle_velocity_T.x(),
        p.paddle_velocity_T.y(), p.paddle_velocity_T.z(), p.paddle_velocity_T.norm(), e * 1e6, tr.clearance,
        p.iterations, p.flight_steps);
  }
  std::printf(
      "hit planner, cold, %zu serves: landing error max %.2f um (prediction vs fine flight %.2f um), ball at "
      "hit vs fine flight %.3f um, iterations max %d, flight steps max %d, |v_p| max %.2f m/s, net clearance "
      "min %.3f m\n",
      sizeof(kServes) / sizeof(kServes[0]), worst_landing * 1e6, worst_prediction * 1e6, worst_model_hit * 1e6,
      worst_iterations, worst_steps, worst_speed, least_clearance);
  CHECK_TRUE(worst_landing < 1e-5);
}

TEST(HitPlanner, AnotherAimPointMovesTheLandingToIt) {
  const Vec3 aims[] = {Vec3(0.45, 0.10, 0.0), Vec3(1.05, -0.10, 0.0), Vec3(0.90, 0.15, 0.0)};
  for (const Vec3& aim : aims) {
    GameScene sc = scene;
    sc.aim_T = aim;
    HitPlanner planner;
    configure(planner, sc);
    for (const int i : {0, 2, 4}) {
      const BallState s0 = launch(sc, kServes[i]);
      const auto r = planner.plan(s0, 0.0);
      if (!r.ok())
        std::printf("aim (%.2f %.2f) serve %d: %s %g\n", aim.x(), aim.y(), i, r.error().what, r.error().value);
      CHECK_TRUE(r.ok());
      if (!r.ok()) continue;
      const Truth tr = fly_truth(sc, s0, 0.0, *r);
      const double e = landing_error(sc, tr);
      std::printf("aim (%.2f %.2f): landing error %.3f um, |v_p| %.2f, clearance %.3f\n", aim.x(), aim.y(), e * 1e6,
                  r->paddle_velocity_T.norm(), tr.clearance);
      CHECK_TRUE(e < 1e-5);
      CHECK_TRUE(tr.clearance > 0.0);
    }
  }
}

TEST(HitPlanner, ABallThatNeverEntersTheReachIsRefused) {
  HitPlanner planner;
  configure(planner, scene);
  // Wide to the robot's left: it bounces at Y = 0.45 and leaves the table at Y > 0.5.
  const BallState wide = launch(scene, Serve{0.10, -0.70, 0.45, 0.45, 0.0, 0.0});
  const auto r = planner.plan(wide, 0.0);
  STATUS_EQUAL(Status::kOutsideWorkspace, r.status());
  CHECK_TRUE(HitRefusal::kNoReachablePoint == planner.last_refusal());
  // Short and low: a ball rolled slowly that dies before the reach.
  BallState slow;
  slow.p = Vec3(-0.3, 0.0, 0.10);
  slow.v = Vec3(-0.8, 0.0, 0.0);
  const auto r2 = planner.plan(slow, 0.0);
  STATUS_EQUAL(Status::kOutsideWorkspace, r2.status());
  // Heading away from the robot: no bounce on its half.
  BallState away;
  away.p = Vec3(-0.5, 0.0, 0.3);
  away.v = Vec3(3.0, 0.0, 1.0);
  const auto r3 = planner.plan(away, 0.0);
  STATUS_EQUAL(Status::kOutsideWorkspace, r3.status());
  CHECK_TRUE(HitRefusal::kNoBounce == planner.last_refusal());
  BallState bad;
  bad.v.x() = std::nan("");
  STATUS_EQUAL(Status::kInvalidArgument, planner.plan(bad, 0.0).status());
}

TEST(HitPlanner, TooFastAndNetAreRefused) {
  HitPlanner planner;
  HitPlannerConfig c = math_config();
  c.hit_plane_offset_m = 0.0;  // at the ready point's plane (nearer the net it needs less)
  configure(planner, scene, c);
  const auto heavy = planner.plan(launch(scene, kBackspin), 0.0);
  STATUS_EQUAL(Status::kDriveLimit, heavy.status());
  CHECK_TRUE(HitRefusal::kTooFast == planner.last_refusal());
  CHECK_TRUE(heavy.error().value > 3.5);
  DOUBLES_EQUAL(3.5, heavy.error().limit, 0.0);

  c = math_config();
  c.min_net_clearance_m = 1.0;  // no return of these clears the net by a metre
  configure(planner, scene, c);
  const auto net = planner.plan(launch(scene, kServes[0]), 0.0);
  STATUS_EQUAL(Status::kOutsideWorkspace, net.status());
  CHECK_TRUE(HitRefusal::kNet == planner.last_refusal());
  c = math_config();
  c.max_iterations = 1;  // one Gauss-Newton step from rest is not enough
  configure(planner, scene, c);
  const auto once = planner.plan(launch(scene, kServes[0]), 0.0);
  STATUS_EQUAL(Status::kTimeout, once.status());
  CHECK_TRUE(HitRefusal::kNotConverged == planner.last_refusal());
}

// The smallest |v_p| on the curve of paddle velocities that land on the aim
// point: v_p is orthogonal to its tangent, the null vector of the landing's
// Jacobian (finite differences of the fine flight).
TEST(HitPlanner, ThePaddleVelocityIsTheSmallestThatLandsOnTheAim) {
  HitPlanner planner;
  configure(planner, scene);
  double worst = 0.0;
  for (const Serve& sv : kServes) {
    const BallState s0 = launch(scene, sv);
    const auto r = planner.plan(s0, 0.0);
    if (!r.ok()) std::printf("kkt: %s %g\n", r.error().what, r.error().value);
    CHECK_TRUE(r.ok());
    if (!r.ok()) continue;
    const Truth tr = fly_truth(scene, s0, 0.0, *r);
    const auto land = [&](const Vec3& v) {
      HitPlan p = *r;
      p.paddle_velocity_T = v;
      return fly_truth(scene, s0, 0.0, p).landing;
    };
    Eigen::Matrix<double, 2, 3> jac;
    for (int j = 0; j < 3; ++j) {
      const double d = 1e-3;
      jac.col(j) =
          (land(r->paddle_velocity_T + d * Vec3::Unit(j)) - land(r->paddle_velocity_T - d * Vec3::Unit(j))).head<2>() /
          (2.0 * d);
    }
    const Vec3 tangent = Vec3(jac.row(0).transpose()).cross(Vec3(jac.row(1).transpose())).normalized();
    const double cosine = std::fabs(tangent.dot(r->paddle_velocity_T)) / r->paddle_velocity_T.norm();
    worst = std::fmax(worst, cosine);
    (void)tr;
  }
  std::printf("smallest |v_p|: |cos(v_p, tangent)| max %.2e\n", worst);
  CHECK_TRUE(worst < 1e-2);
}

// A 1 mm change of the ball's position, or 1 mm/s of its velocity, moves the hit a little.
TEST(HitPlanner, TheHitMovesLittleWithTheEstimate) {
  HitPlanner planner;
  configure(planner, scene);
  double worst_p = 0.0;
  double worst_v = 0.0;
  for (const Serve& sv : kServes) {
    const BallState s0 = launch(scene, sv);
    const auto base = planner.plan(s0, 0.0);
    CHECK_TRUE(base.ok());
    if (!base.ok()) continue;
    for (int axis = 0; axis < 3; ++axis) {
      for (const double sign : {-1.0, 1.0}) {
        BallState dp = s0;
        dp.p[axis] += sign * 1e-3;
        BallState dv = s0;
        dv.v[axis] += sign * 1e-3;
        const auto rp = planner.plan(dp, 0.0);
        const auto rv = planner.plan(dv, 0.0);
        CHECK_TRUE(rp.ok() && rv.ok());
        if (!rp.ok() || !rv.ok()) continue;
        worst_p = std::fmax(worst_p, (rp->paddle_centre_T - base->paddle_centre_T).norm());
        worst_v = std::fmax(worst_v, (rv->paddle_centre_T - base->paddle_centre_T).norm());
      }
    }
  }
  std::printf("stability: hit moved by at most %.3f mm per mm of position, %.3f mm per mm/s of velocity\n",
              worst_p * 1e3, worst_v * 1e3);
  CHECK_TRUE(worst_p < 2e-3);
  CHECK_TRUE(worst_v < 1e-3);
}

// Planned again and again as the ball flies (its exact state at each time, through
// the bounce), the hit stays where it was, and the warm start saves iterations.
TEST(HitPlanner, TheHitStaysPutAsTheBallFlies) {
  HitPlanner planner;
  configure(planner, scene);
  const HitPlannerConfig config;
  double worst = 0.0;
  double worst_t = 0.0;
  int warm_iterations = 0;
  int warm_steps = 0;
  int plans = 0;
  for (const Serve& sv : kServes) {
    planner.reset();
    const BallState s0 = launch(scene, sv);
    const auto first = planner.plan(s0, 0.0);
    CHECK_TRUE(first.ok());
    if (!first.ok()) continue;
    bool past_bounce = false;
    for (double t = 0.01; t < first->t_hit_s - config.lead_s - 1e-3; t += 0.01) {
      const BallState s = fly_over_table(scene, s0, t, kFine);
      past_bounce = past_bounce || t > first->t_bounce_s;
      const auto r = planner.plan(s, t);
      if (!r.ok()) {
        std::printf("flying: t %.3f (bounce %.3f, hit %.3f): %s\n", t, first->t_bounce_s, first->t_hit_s,
                    to_string(planner.last_refusal()));
      }
      CHECK_TRUE(r.ok());
      if (!r.ok()) continue;
      worst = std::fmax(worst, (r->paddle_centre_T - first->paddle_centre_T).norm());
      worst_t = std::fmax(worst_t, std::fabs(r->t_hit_s - first->t_hit_s));
      warm_iterations = std::max(warm_iterations, r->iterations);
      warm_steps = std::max(warm_steps, r->flight_steps);
      ++plans;
    }
    CHECK_TRUE(past_bounce);
    // Estimated after the bounce by a planner that did not see it: told so, the same hit.
    const double t = first->t_bounce_s + 0.01;
    const BallState s = fly_over_table(scene, s0, t, kFine);
    HitPlanner fresh;
    configure(fresh, scene);
    STATUS_EQUAL(Status::kOutsideWorkspace, fresh.plan(s, t).status());
    CHECK_TRUE(HitRefusal::kNoBounce == fresh.last_refusal());
    const auto told = fresh.plan(s, t, true, first->t_bounce_s);
    CHECK_TRUE(told.ok());
    if (told.ok()) CHECK_TRUE((told->paddle_centre_T - first->paddle_centre_T).norm() < 1e-5);
  }
  std::printf(
      "as the ball flies (%d plans): hit moved by at most %.3f um, %.3f us; warm iterations max %d, flight "
      "steps max %d\n",
      plans, worst * 1e6, worst_t * 1e6, warm_iterations, warm_steps);
  CHECK_TRUE(worst < 1e-5);
  CHECK_TRUE(worst_t < 1e-5);
  CHECK_TRUE(warm_iterations <= 1);
}

// Closer than lead_s to the preferred plane, the hit comes lead_s after now,
// further along the path: never a point the ball has passed.
TEST(HitPlanner, TheHitIsAtLeastTheLeadAhead) {
  HitPlanner planner;
  configure(planner, scene);
  const HitPlannerConfig config;
  const BallState s0 = launch(scene, kServes[0]);
  const auto first = planner.plan(s0, 0.0);
  CHECK_TRUE(first.ok());
  const double t = first->t_hit_s - 0.5 * config.lead_s;
  const BallState s = fly_over_table(scene, s0, t, kFine);
  const auto late = planner.plan(s, t);
  CHECK_TRUE(late.ok());
  DOUBLES_EQUAL(t + config.lead_s, late->t_hit_s, 1e-9);
  CHECK_TRUE(late->ball_at_hit.p.x() < first->ball_at_hit.p.x());
  const Truth tr = fly_truth(scene, s, t, *late);
  CHECK_TRUE(landing_error(scene, tr) < 1e-5);
  // Past the whole reach: refused.
  const double gone = first->t_hit_s + 0.25;
  const auto r = planner.plan(fly_over_table(scene, s0, gone, kFine), gone);
  STATUS_EQUAL(Status::kOutsideWorkspace, r.status());
}

TEST(HitPlanner, TheTargetIsThePlatformAtTheHit) {
  HitPlanner planner;
  configure(planner, scene);
  const auto r = planner.plan(launch(scene, kServes[1]), 0.0);
  CHECK_TRUE(r.ok());
  const TargetRequest t = make_target(*r, 7, 12.5);
  LONGS_EQUAL(7, t.id);
  DOUBLES_EQUAL(12.5, t.t_arrive_s, 0.0);
  CHECK_TRUE((t.p_m - r->platform_B).norm() == 0.0);
  CHECK_TRUE((t.v_m_s - r->platform_velocity_B).norm() == 0.0);
  // The platform centre (B) is the paddle centre (T) less the offset: T = (-1.45 + x, -y, 1.05 - z).
  const Vec3 paddle_T(-1.45 + t.p_m.x() + 0.08, -t.p_m.y(), 1.05 - t.p_m.z() - 0.05);
  CHECK_TRUE((paddle_T - r->paddle_centre_T).norm() < 1e-12);
}

TEST(HitPlanner, PlanningDoesNotAllocate) {
  HitPlanner planner;
  configure(planner, scene);
  BallState serves[4];
  for (int i = 0; i < 4; ++i) serves[i] = launch(scene, kServes[i]);
  int ok = 0;
  {
    robotenis::test::AllocScope scope;
    for (int i = 0; i < 4; ++i) {
      const auto r = planner.plan(serves[i], 0.0);
      ok += r.ok() ? 1 : 0;
      ok += planner.plan(serves[i], 0.0).ok() ? 1 : 0;  // warm
    }
    BallState away;
    away.v = Vec3(3.0, 0.0, 1.0);
    ok += planner.plan(away, 0.0).ok() ? 1 : 0;  // refused
    CHECK_EQUAL(0U, scope.count());
  }
  LONGS_EQUAL(8, ok);
}

// What the steps of the incoming path and of the return cost in landing error
// (against the fine flight) and in flight steps.
TEST(HitPlanner, StepSizesAgainstTheFineFlight) {
  const double incoming[] = {0.002, 0.005, 0.010};
  const double returns[] = {0.002, 0.005, 0.010, 0.020};
  for (const double hi : incoming) {
    for (const double hr : returns) {
      HitPlannerConfig c = math_config();
      c.incoming_step_s = hi;
      c.return_step_s = hr;
      HitPlanner planner;
      configure(planner, scene, c);
      double worst = 0.0;
      int steps = 0;
      for (const Serve& sv : kServes) {
        planner.reset();
        const BallState s0 = launch(scene, sv);
        const auto r = planner.plan(s0, 0.0);
        CHECK_TRUE(r.ok());
        if (!r.ok()) continue;
        worst = std::fmax(worst, landing_error(scene, fly_truth(scene, s0, 0.0, *r)));
        steps = std::max(steps, r->flight_steps);
      }
      std::printf("steps %.0f ms incoming, %.0f ms return: landing error max %.3f um, flight steps max %d (cold)\n",
                  hi * 1e3, hr * 1e3, worst * 1e6, steps);
    }
  }
}

// Serves drawn from SPEC 10's distribution (seeded): what share the planner
// returns, why it refuses the others, and what a plan costs. Every accepted
// plan must land on the aim point over the net in the fine flight.
TEST(HitPlanner, ServesOfTheSpecDistribution) {
  HitPlanner planner;
  configure(planner, scene);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto u = [&](double a, double b) { return a + (b - a) * u01(rng); };
  int counts[10] = {};
  int accepted = 0;
  int drawn = 0;
  double worst = 0.0;
  double worst_us = 0.0;
  double times_us[40] = {};
  int worst_steps = 0;
  for (int i = 0; i < 40; ++i) {
    const Serve sv{u(-0.15, 0.15), u(-0.9, -0.5), u(-0.2, 0.2), u(0.35, 0.55), u(-30.0, 30.0), u(-10.0, 10.0)};
    const BallState s0 = launch(scene, sv);
    ++drawn;
    planner.reset();
    const auto start = std::chrono::steady_clock::now();
    const auto r = planner.plan(s0, 0.0);
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    worst_us = std::fmax(worst_us, us);
    times_us[i] = us;
    ++counts[static_cast<int>(planner.last_refusal())];
    if (!r.ok()) {
      std::printf("spec serve %d (spin Y %.1f rev/s, Z %.1f): %s (%.2f)\n", i, sv.spin_y_rps, sv.spin_z_rps,
                  to_string(planner.last_refusal()), r.error().value);
      continue;
    }
    ++accepted;
    worst_steps = std::max(worst_steps, r->flight_steps);
    const Truth tr = fly_truth(scene, s0, 0.0, *r);
    worst = std::fmax(worst, landing_error(scene, tr));
    CHECK_TRUE(tr.clearance > 0.0);
  }
  std::sort(times_us, times_us + 40);
  std::printf(
      "spec serves: %d of %d planned (too fast %d, no reachable point %d, net %d, other %d); landing error max "
      "%.3f um; flight steps max %d; plan time (cold, a shared PC, no assertion) median %.0f us, max %.0f us\n",
      accepted, drawn, counts[static_cast<int>(HitRefusal::kTooFast)],
      counts[static_cast<int>(HitRefusal::kNoReachablePoint)], counts[static_cast<int>(HitRefusal::kNet)],
      drawn - accepted - counts[static_cast<int>(HitRefusal::kTooFast)] -
          counts[static_cast<int>(HitRefusal::kNoReachablePoint)] - counts[static_cast<int>(HitRefusal::kNet)],
      worst * 1e6, worst_steps, times_us[20], worst_us);
  CHECK_TRUE(worst < 1e-5);
}

TEST(HitPlanner, TheAimFollowsTheHitAcrossTheTable) {
  // Y_aim = aim.y + follow x (Y_hit - aim.y): the return lands there (its X on the aim point's).
  for (const double follow : {0.5, 1.0}) {
    HitPlanner planner;
    HitPlannerConfig c = math_config();
    c.aim_follow_y = follow;
    configure(planner, scene, c);
    for (const Serve& sv : kServes) {
      const auto r = planner.plan(launch(scene, sv), 0.0);
      if (!r.ok()) continue;
      const double y_aim = scene.aim_T.y() + follow * (r->ball_at_hit.p.y() - scene.aim_T.y());
      DOUBLES_EQUAL(y_aim, r->landing_T.y(), 1e-3);
      DOUBLES_EQUAL(scene.aim_T.x(), r->landing_T.x(), 1e-3);
    }
  }
  HitPlannerConfig bad = math_config();
  bad.aim_follow_y = 1.5;
  CHECK_FALSE(bad.validate().ok());
}

TEST(HitPlanner, ApproachRoomKeepsTheHitAwayFromTheBoxSideThePaddleComesFrom) {
  // With a paddle velocity v from the plan before, the box is shrunk by |v_i| |v| / (2 a) on each axis:
  // replanned, the hit lies at least that far inside it (here checked on the re-plan of each serve).
  HitPlannerConfig c = math_config();
  c.approach_accel_m_s2 = 40.0;
  int checked = 0;
  for (const Serve& sv : kServes) {
    HitPlanner planner;
    configure(planner, scene, c);
    const BallState b = launch(scene, sv);
    const auto first = planner.plan(b, 0.0);
    if (!first.ok()) continue;
    const auto again = planner.plan(b, 0.0);
    if (!again.ok()) continue;
    const Vec3 v = first->paddle_velocity_T;
    const Vec3 room = v.cwiseAbs() * (v.norm() / (2.0 * c.approach_accel_m_s2));
    const Vec3 p = again->ball_at_hit.p;
    CHECK_TRUE(in_box(p, planner.ball_box_min_T() + room, planner.ball_box_max_T() - room, 1e-6));
    ++checked;
  }
  CHECK_TRUE(checked >= 4);
  HitPlannerConfig bad = math_config();
  bad.approach_accel_m_s2 = -1.0;
  CHECK_FALSE(bad.validate().ok());
}
