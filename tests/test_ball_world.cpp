// The simulated world of the game against closed forms and physics: the
// flight (a parabola without air, the analytic speed decay of quadratic drag),
// the integration step, the table's and the paddle's contacts (restitution,
// Coulomb friction sliding and rolling), the net, the serve launcher (its
// bounce point and time, the net, the same serves from the same seed), the
// cameras' statistics (dropouts, noise, latency) and reachability.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "game/ball.hpp"
#include "game/camera.hpp"
#include "host_sim/world/ball_world.hpp"
#include "host_sim/world/cameras.hpp"
#include "host_sim/world/random.hpp"
#include "host_sim/world/serve.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::Limits;
using robotenis::Status;
using robotenis::Vec3;
using robotenis::game::BallParams;
using robotenis::game::BallState;
using robotenis::game::contact;
using robotenis::game::ContactOutcome;
using robotenis::game::ContactParams;
using robotenis::game::Detection;
using robotenis::game::GameScene;
using robotenis::host_sim::BallWorld;
using robotenis::host_sim::BallWorldParams;
using robotenis::host_sim::CameraSim;
using robotenis::host_sim::CameraSimParams;
using robotenis::host_sim::Launcher;
using robotenis::host_sim::Reach;
using robotenis::host_sim::Serve;
using robotenis::host_sim::ServeOutcome;
using robotenis::host_sim::ServeParams;
using robotenis::host_sim::WorldEvent;

namespace {

constexpr double kPi = 3.14159265358979323846;
const Vec3 kFarPaddle(50.0, 0.0, 10.0);  // out of the ball's way

BallWorld make_world(const GameScene& scene, double step_s = 0.25e-3) {
  BallWorldParams p;
  p.step_s = step_s;
  auto w = BallWorld::make(scene, p);
  CHECK_TRUE(w.ok());
  return *w;
}

bool has(const BallWorld& w, WorldEvent e) {
  for (const auto& r : w.events()) {
    if (r.kind == e) return true;
  }
  return false;
}

double event_t(const BallWorld& w, WorldEvent e) {
  for (const auto& r : w.events()) {
    if (r.kind == e) return r.t_s;
  }
  return -1.0;
}

// Steps `w` in 1 ms periods to `t_end` with the paddle far away.
void fly_world(BallWorld& w, double t_end) {
  const double t0 = w.t();
  for (int i = 1; t0 + 1e-3 * i <= t_end + 1e-12; ++i) {
    CHECK_TRUE(w.step(t0 + 1e-3 * i, kFarPaddle, Vec3::Zero()).ok());
  }
}

Serve centre_serve(const GameScene& scene) {
  auto l = Launcher::make(scene, ServeParams{}, 1);
  CHECK_TRUE(l.ok());
  auto s = l->aim(Vec3(1.60, 0.0, 0.25), -0.7, 0.0, 0.45, 0.0, 0.0);
  CHECK_TRUE(s.ok());
  return *s;
}

}  // namespace

TEST_GROUP(BallFlight){};

// Without air the flight is the parabola p0 + v0 t - g t^2 / 2 ez (RK4 is exact on it).
TEST(BallFlight, WithoutAirAParabola) {
  GameScene scene;
  scene.ball.drag_coefficient = 0.0;
  scene.ball.lift_coefficient = 0.0;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(-2.5, 0.2, 3.0);
  s.v = Vec3(-0.5, 0.3, 2.0);
  s.w = Vec3(10.0, 50.0, -20.0);  // no lift: the spin does nothing
  w.serve(s, 0.0);
  fly_world(w, 1.0);
  const double t = 1.0;
  const Vec3 expect = s.p + s.v * t - Vec3(0.0, 0.0, 0.5 * 9.81 * t * t);
  CHECK_TRUE(w.alive());
  DOUBLES_EQUAL(0.0, (w.ball().p - expect).norm(), 1e-9);
  DOUBLES_EQUAL(0.0, (w.ball().v - (s.v - Vec3(0.0, 0.0, 9.81 * t))).norm(), 1e-9);
}

// Quadratic drag alone: the speed 1 / (1/v0 + k t), k = rho C_D A / (2 m), the
// distance ln(1 + k v0 t) / k, along a fixed direction.
TEST(BallFlight, DragAloneTheAnalyticSpeedDecay) {
  GameScene scene;
  scene.ball.gravity_mps2 = 0.0;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(-1.0, 0.0, 1.0);
  s.v = Vec3(15.0, 4.0, 2.0);
  w.serve(s, 0.0);
  fly_world(w, 0.2);
  const BallParams& b = scene.ball;
  const double k = b.air_density_kg_m3 * b.drag_coefficient * kPi * b.radius_m * b.radius_m / (2.0 * b.mass_kg);
  const double v0 = s.v.norm();
  const double t = 0.2;
  const double v = 1.0 / (1.0 / v0 + k * t);
  const double dist = std::log(1.0 + k * v0 * t) / k;
  DOUBLES_EQUAL(v, w.ball().v.norm(), 1e-9);
  DOUBLES_EQUAL(0.0, (w.ball().v.normalized() - s.v.normalized()).norm(), 1e-12);
  DOUBLES_EQUAL(0.0, (w.ball().p - (s.p + dist * s.v.normalized())).norm(), 1e-9);
}

// The Magnus force alone (no gravity, no drag, the spin across the velocity):
// dv/dt = k w x v with k = rho C_L A r / (2 m) turns the velocity about w at the
// rate k |w|, a circle at constant speed; backspin lifts a ball flying along -X.
TEST(BallFlight, MagnusAloneACircle) {
  GameScene scene;
  scene.ball.gravity_mps2 = 0.0;
  scene.ball.drag_coefficient = 0.0;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(-1.6, 0.0, 3.0);
  s.v = Vec3(-5.0, 0.0, 0.0);
  s.w = Vec3(0.0, 100.0, 0.0);
  w.serve(s, 0.0);
  fly_world(w, 0.3);
  const BallParams& b = scene.ball;
  const double k =
      b.air_density_kg_m3 * b.lift_coefficient * kPi * b.radius_m * b.radius_m * b.radius_m / (2.0 * b.mass_kg);
  const double rate = k * 100.0;
  const double th = rate * 0.3;
  const double v = 5.0;
  DOUBLES_EQUAL(0.0, (w.ball().v - Vec3(-v * std::cos(th), 0.0, v * std::sin(th))).norm(), 1e-9);
  DOUBLES_EQUAL(0.0, (w.ball().p - (s.p + v / rate * Vec3(-std::sin(th), 0.0, 1.0 - std::cos(th)))).norm(), 1e-9);
  CHECK_TRUE(w.ball().p.z() > s.p.z());
}

// Halving the world's step changes a 1 s flight (a serve with spin, its bounce) by < 0.1 mm.
TEST(BallFlight, HalvingTheStepChangesLittle) {
  GameScene scene;
  auto l = Launcher::make(scene, ServeParams{}, 7);
  CHECK_TRUE(l.ok());
  auto serve = l->aim(Vec3(1.60, 0.1, 0.25), -0.6, -0.1, 0.50, 25.0, -8.0);
  CHECK_TRUE(serve.ok());
  BallWorld a = make_world(scene, 0.5e-3);
  BallWorld b = make_world(scene, 0.25e-3);
  a.serve(serve->initial, 0.0);
  b.serve(serve->initial, 0.0);
  double worst = 0.0;
  for (int i = 1; i <= 1000; ++i) {
    CHECK_TRUE(a.step(1e-3 * i, kFarPaddle, Vec3::Zero()).ok());
    CHECK_TRUE(b.step(1e-3 * i, kFarPaddle, Vec3::Zero()).ok());
    if (a.alive() && b.alive()) worst = std::fmax(worst, (a.ball().p - b.ball().p).norm());
  }
  std::printf("\n  step halving: worst position difference over 1 s %.3g mm\n", worst * 1e3);
  // SPEC: < 0.1 mm; RK4 at these steps is far inside it (the event location, 1e-9 s, dominates).
  CHECK_TRUE(worst < 1e-9);
  DOUBLES_EQUAL(event_t(a, WorldEvent::kBounce), event_t(b, WorldEvent::kBounce), 1e-8);
}

TEST_GROUP(Contacts){};

// The normal part reversed times the restitution, exactly; without spin and
// friction (restitution 1) the ball leaves at the mirrored angle.
TEST(Contacts, TableRestitutionAndMirror) {
  const BallParams b;
  BallState in;
  in.v = Vec3(1.0, 0.5, -3.0);
  const ContactOutcome e = contact(b, in, Vec3::UnitZ(), Vec3::Zero(), ContactParams{0.9, 0.25});
  DOUBLES_EQUAL(2.7, e.out.v.z(), 1e-12);
  const ContactOutcome m = contact(b, in, Vec3::UnitZ(), Vec3::Zero(), ContactParams{1.0, 0.0});
  DOUBLES_EQUAL(0.0, (m.out.v - Vec3(1.0, 0.5, 3.0)).norm(), 1e-12);
  DOUBLES_EQUAL(0.0, m.out.w.norm(), 1e-12);
  // A ball leaving the surface is untouched.
  in.v.z() = 1.0;
  const ContactOutcome u = contact(b, in, Vec3::UnitZ(), Vec3::Zero(), ContactParams{});
  DOUBLES_EQUAL(0.0, (u.out.v - in.v).norm(), 0.0);
}

// Through the world: the bounce found to the instant over the table, the
// normal velocity reversed times 0.9 (no air, no friction: tangential unchanged).
TEST(Contacts, WorldBounceOnTheTable) {
  GameScene scene;
  scene.ball.drag_coefficient = 0.0;
  scene.ball.lift_coefficient = 0.0;
  scene.table.contact.friction = 0.0;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(-0.5, 0.1, 0.5);
  s.v = Vec3(-1.0, 0.2, 0.0);
  w.serve(s, 0.0);
  fly_world(w, 0.4);
  const double g = 9.81;
  const double tb = std::sqrt(2.0 * (0.5 - scene.ball.radius_m) / g);  // the centre reaches Z = r
  CHECK_TRUE(has(w, WorldEvent::kBounce));
  DOUBLES_EQUAL(tb, event_t(w, WorldEvent::kBounce), 2e-9);
  const double vz_out = 0.9 * g * tb;
  const double t = 0.4 - tb;
  // The bounce is located to 1e-9 s: the velocity to (1 + e) g 1e-9 = 1.9e-8 m/s.
  std::printf("\n  table bounce: vz error %.3g m/s, z error %.3g m\n", w.ball().v.z() - (vz_out - g * t),
              w.ball().p.z() - (scene.ball.radius_m + vz_out * t - 0.5 * g * t * t));
  DOUBLES_EQUAL(vz_out - g * t, w.ball().v.z(), 2e-8);
  DOUBLES_EQUAL(scene.ball.radius_m + vz_out * t - 0.5 * g * t * t, w.ball().p.z(), 2e-8);
  DOUBLES_EQUAL(-1.0, w.ball().v.x(), 1e-12);
  DOUBLES_EQUAL(0.2, w.ball().v.y(), 1e-12);
}

// A ball with much slip slides: the tangential impulse is mu times the normal one,
// against the slip, and its angular impulse spins the ball about the centre.
TEST(Contacts, SlidingTakesMuTimesTheNormalImpulse) {
  const BallParams b;
  BallState in;
  in.v = Vec3(5.0, 0.0, -3.0);
  const ContactOutcome c = contact(b, in, Vec3::UnitZ(), Vec3::Zero(), ContactParams{0.9, 0.25});
  CHECK_FALSE(c.rolling);
  const double jn = b.mass_kg * 1.9 * 3.0;
  DOUBLES_EQUAL(jn, c.normal_impulse_Ns, 1e-15);
  const Vec3 jt = b.mass_kg * (c.out.v - in.v) - jn * Vec3::UnitZ();
  DOUBLES_EQUAL(0.25 * jn, jt.norm(), 1e-15);
  DOUBLES_EQUAL(-0.25 * jn, jt.x(), 1e-15);
  // dw = (r_contact x J_t) / I, r_contact = -r ez: about +Y, 0.25 jn r / I.
  const double inertia = 2.0 / 3.0 * b.mass_kg * b.radius_m * b.radius_m;
  DOUBLES_EQUAL(0.25 * jn * b.radius_m / inertia, c.out.w.y(), 1e-9);
  DOUBLES_EQUAL(0.0, c.out.w.x(), 1e-12);
  DOUBLES_EQUAL(0.0, c.out.w.z(), 1e-12);
}

// A ball with little slip (and spin) rolls: its contact point leaves without tangential velocity.
TEST(Contacts, RollingStopsTheContactPoint) {
  const BallParams b;
  BallState in;
  in.v = Vec3(0.3, -0.2, -3.0);
  in.w = Vec3(5.0, 10.0, 30.0);
  const ContactOutcome c = contact(b, in, Vec3::UnitZ(), Vec3::Zero(), ContactParams{0.9, 0.25});
  CHECK_TRUE(c.rolling);
  const Vec3 point = c.out.v + c.out.w.cross(Vec3(0.0, 0.0, -b.radius_m));
  DOUBLES_EQUAL(0.0, point.x(), 1e-12);
  DOUBLES_EQUAL(0.0, point.y(), 1e-12);
  DOUBLES_EQUAL(2.7, c.out.v.z(), 1e-12);
  // The spin about the normal is untouched by a tangential impulse.
  DOUBLES_EQUAL(30.0, c.out.w.z(), 1e-12);
}

// The paddle moving towards the ball: the world finds the contact when the
// centre is a radius from the face (closed form without air), reverses the
// relative normal velocity times 0.85 and records the hit's offset and time.
TEST(Contacts, PaddleMovingTowardsTheBall) {
  GameScene scene;
  scene.ball.drag_coefficient = 0.0;
  scene.ball.lift_coefficient = 0.0;
  scene.ball.gravity_mps2 = 0.0;
  BallWorld w = make_world(scene);
  const Vec3 n = w.paddle_normal_T();
  DOUBLES_EQUAL(std::cos(15.0 * kPi / 180.0), n.x(), 1e-12);
  DOUBLES_EQUAL(std::sin(15.0 * kPi / 180.0), n.z(), 1e-12);
  const Vec3 c0(-1.4, 0.0, 0.3);
  const Vec3 vp = 2.0 * n + Vec3(0.0, 0.0, 0.0);
  const Vec3 side(0.0, 1.0, 0.0);  // in the face's plane
  BallState s;
  s.p = c0 + 0.5 * n + 0.03 * side;
  s.v = -8.0 * n;
  w.serve(s, 0.0);
  for (int i = 1; i <= 100; ++i) {
    const double t0 = 1e-3 * (i - 1);
    CHECK_TRUE(w.step(1e-3 * i, c0 + t0 * vp, vp).ok());
  }
  CHECK_TRUE(w.was_hit());
  const double t_hit = (0.5 - scene.ball.radius_m) / (8.0 + 2.0);
  DOUBLES_EQUAL(t_hit, w.hit_t_s(), 2e-9);
  DOUBLES_EQUAL(0.03, w.hit_offset_m(), 1e-9);
  DOUBLES_EQUAL(-0.85 * (s.v - vp).dot(n), (w.hit_velocity_T() - vp).dot(n), 1e-12);
  DOUBLES_EQUAL(t_hit, event_t(w, WorldEvent::kHit), 2e-9);
}

// A ball passing beside the disc is not hit.
TEST(Contacts, PaddleMissedBeside) {
  GameScene scene;
  scene.ball.gravity_mps2 = 0.0;
  BallWorld w = make_world(scene);
  const Vec3 n = w.paddle_normal_T();
  const Vec3 c0(-1.4, 0.0, 0.3);
  BallState s;
  s.p = c0 + 0.5 * n + Vec3(0.0, 0.08, 0.0);  // 80 mm beside the 75 mm disc
  s.v = -8.0 * n;
  w.serve(s, 0.0);
  for (int i = 1; i <= 100; ++i) CHECK_TRUE(w.step(1e-3 * i, c0, Vec3::Zero()).ok());
  CHECK_FALSE(w.was_hit());
}

TEST_GROUP(Net){};

// A low ball is stopped at the net (X = 0) and, not hit, is a miss; a high one passes.
TEST(Net, StopsALowBall) {
  GameScene scene;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(0.5, 0.3, 0.1);
  s.v = Vec3(-5.0, 0.0, 0.0);
  w.serve(s, 0.0);
  fly_world(w, 0.3);
  CHECK_TRUE(has(w, WorldEvent::kNet));
  CHECK_TRUE(has(w, WorldEvent::kMiss));
  CHECK_FALSE(w.alive());
  DOUBLES_EQUAL(0.0, w.ball().p.x(), 1e-12);
  CHECK_TRUE(w.outcome() == ServeOutcome::kMiss);
  const double tn = event_t(w, WorldEvent::kNet);
  CHECK_TRUE(tn > 0.09 && tn < 0.11);  // 0.5 m at a little under 5 m/s

  BallWorld high = make_world(scene);
  s.p.z() = 0.3;
  high.serve(s, 0.0);
  fly_world(high, 0.15);
  CHECK_FALSE(has(high, WorldEvent::kNet));
  CHECK_TRUE(high.ball().p.x() < 0.0);
}

TEST_GROUP(Launcher){};

TEST(Launcher, ValidationNamesTheField) {
  ServeParams p;
  CHECK_TRUE(p.validate().ok());
  p.bounce_x_min_m = -0.4;
  auto e = p.validate();
  CHECK_TRUE(e.status() == Status::kInvalidArgument);
  STRCMP_CONTAINS("serve.bounce_x_min_m", e.error().what);
  p = ServeParams{};
  p.flight_time_min_s = 0.0;
  STRCMP_CONTAINS("serve.flight_time_min_s", p.validate().error().what);
  p = ServeParams{};
  p.spin_z_max_rev_s = std::nan("");
  STRCMP_CONTAINS("serve.spin_z_max_rev_s", p.validate().error().what);
  p = ServeParams{};
  p.max_draws = 0;
  CHECK_FALSE(Launcher::make(GameScene{}, p, 1).ok());
  // The scene is checked too, by every part of the world.
  GameScene bad;
  bad.ball.mass_kg = -1.0;
  CHECK_TRUE(Launcher::make(bad, ServeParams{}, 1).status() == Status::kInvalidArgument);
  CHECK_TRUE(BallWorld::make(bad).status() == Status::kInvalidArgument);
  CHECK_TRUE(CameraSim::make(bad, CameraSimParams{}, 1).status() == Status::kInvalidArgument);
  BallWorldParams wp;
  wp.step_s = 0.0;
  STRCMP_CONTAINS("world.step_s", BallWorld::make(GameScene{}, wp).error().what);
}

// Every drawn serve reaches its bounce point (to < 1 mm) at its drawn time in
// the world, clears the net, and its drawn values lie in the distribution.
TEST(Launcher, HitsItsBouncePointAndClearsTheNet) {
  GameScene scene;
  auto l = Launcher::make(scene, ServeParams{}, 2026);
  CHECK_TRUE(l.ok());
  double worst_mm = 0.0;
  double worst_dt = 0.0;
  double least_clearance = 1.0;
  for (int i = 0; i < 30; ++i) {
    auto s = l->draw();
    CHECK_TRUE(s.ok());
    CHECK_TRUE(s->flight_time_s >= 0.35 && s->flight_time_s <= 0.55);
    CHECK_TRUE(s->bounce_T.x() >= -0.9 && s->bounce_T.x() <= -0.5);
    CHECK_TRUE(std::fabs(s->bounce_T.y()) <= 0.2);
    CHECK_TRUE(std::fabs(s->spin_y_rev_s) <= 30.0 && std::fabs(s->spin_z_rev_s) <= 10.0);
    DOUBLES_EQUAL(1.60, s->initial.p.x(), 0.0);
    DOUBLES_EQUAL(0.25, s->initial.p.z(), 0.0);
    CHECK_TRUE(std::fabs(s->initial.p.y()) <= 0.15);
    DOUBLES_EQUAL(2.0 * kPi * s->spin_y_rev_s, s->initial.w.y(), 1e-12);
    BallWorld w = make_world(scene);
    w.serve(s->initial, 10.0);
    // Step to the bounce, watching the crossing of X = 0 tick by tick.
    double z_at_net = -1.0;
    Vec3 prev = s->initial.p;
    for (int k = 1; k <= 700 && w.bounces() == 0; ++k) {
      CHECK_TRUE(w.step(10.0 + 1e-3 * k, kFarPaddle, Vec3::Zero()).ok());
      const Vec3 p = w.ball().p;
      if (prev.x() > 0.0 && p.x() <= 0.0) z_at_net = prev.z() + (p.z() - prev.z()) * prev.x() / (prev.x() - p.x());
      prev = p;
    }
    CHECK_FALSE(has(w, WorldEvent::kNet));
    const auto& ev = w.events();
    CHECK_TRUE(ev.size() >= 2 && ev[1].kind == WorldEvent::kBounce);
    worst_mm = std::fmax(worst_mm, 1e3 * (ev[1].p_T - s->bounce_T).norm());
    worst_dt = std::fmax(worst_dt, std::fabs(ev[1].t_s - 10.0 - s->flight_time_s));
    // Linear interpolation over 1 ms is within a few micrometres of the curve.
    least_clearance = std::fmin(least_clearance, z_at_net - (scene.table.net_height_m + scene.ball.radius_m));
    CHECK_TRUE(s->net_clearance_m > 0.0);
  }
  std::printf("\n  launcher: worst bounce point %.3g mm, time %.3g s, least net clearance %.1f mm\n", worst_mm,
              worst_dt, least_clearance * 1e3);
  // Required < 1 mm; the solve lands to 1e-8 m and the world locates the bounce to 1e-9 s.
  CHECK_TRUE(worst_mm < 2e-5);
  CHECK_TRUE(worst_dt < 3e-9);
  CHECK_TRUE(least_clearance > 0.0);
}

// The same seed gives the same serves (to the bit); another seed others. The
// uniforms come from the engine's raw output, which the standard fixes: the
// first number of the default-seeded mt19937_64 is 14514284786278117030.
TEST(Launcher, SameSeedSameServes) {
  std::mt19937_64 g;  // seed 5489
  DOUBLES_EQUAL(static_cast<double>(14514284786278117030ULL >> 11U) / 9007199254740992.0,
                robotenis::host_sim::uniform01(g), 0.0);
  GameScene scene;
  auto a = Launcher::make(scene, ServeParams{}, 99);
  auto b = Launcher::make(scene, ServeParams{}, 99);
  auto c = Launcher::make(scene, ServeParams{}, 100);
  for (int i = 0; i < 5; ++i) {
    const Serve sa = *a->draw();
    const Serve sb = *b->draw();
    const Serve sc = *c->draw();
    CHECK_TRUE(sa.initial.p == sb.initial.p && sa.initial.v == sb.initial.v && sa.initial.w == sb.initial.w);
    CHECK_TRUE(sa.bounce_T == sb.bounce_T && sa.flight_time_s == sb.flight_time_s);
    CHECK_FALSE(sa.bounce_T == sc.bounce_T);
  }
}

// A serve that cannot clear the net (low, fast, bouncing just behind it) is
// drawn again and finally refused, naming the net.
TEST(Launcher, NetRefusedAfterBoundedDraws) {
  ServeParams p;
  p.bounce_x_min_m = -0.05;
  p.bounce_x_max_m = -0.05;
  p.flight_time_min_s = 0.15;
  p.flight_time_max_s = 0.15;
  p.launcher_z_m = 0.10;
  p.max_draws = 3;
  auto l = Launcher::make(GameScene{}, p, 5);
  CHECK_TRUE(l.ok());
  auto s = l->draw();
  CHECK_TRUE(s.status() == Status::kUnreachable);
  STRCMP_CONTAINS("net", s.error().what);
  STRCMP_CONTAINS("3 draws", s.error().context.data());
}

TEST_GROUP(Cameras){};

TEST(Cameras, ValidationNamesTheField) {
  CameraSimParams p;
  CHECK_TRUE(p.validate().ok());
  p.rate_hz = 0.0;
  STRCMP_CONTAINS("rate_hz", p.validate().error().what);
  p = CameraSimParams{};
  p.sigma_px = -0.1;
  STRCMP_CONTAINS("sigma_px", p.validate().error().what);
  p = CameraSimParams{};
  p.dropout = 1.5;
  STRCMP_CONTAINS("dropout", p.validate().error().what);
  p = CameraSimParams{};
  p.latency_s = -1e-3;
  STRCMP_CONTAINS("latency_s", p.validate().error().what);
  CHECK_FALSE(CameraSim::make(GameScene{}, p, 1).ok());
}

// Over many frames: each camera loses about 2 % (within 4 binomial standard
// deviations), the noise's sample sigma is 0.5 px (within 5 standard errors)
// around the exact projection, frames are k / rate, delivered exactly 8 ms later.
TEST(Cameras, DropoutNoiseAndLatency) {
  GameScene scene;
  auto cams = CameraSim::make(scene, CameraSimParams{}, 31);
  CHECK_TRUE(cams.ok());
  const Vec3 ball(-1.0, 0.1, 0.4);
  const auto exact0 = cams->cameras()[0].project(ball);
  const auto exact1 = cams->cameras()[1].project(ball);
  CHECK_TRUE(exact0.ok() && exact1.ok());
  constexpr int kFrames = 20000;
  int lost[2] = {0, 0};
  double sum = 0.0;
  double sum2 = 0.0;
  int n = 0;
  Detection out[4];
  for (int k = 0; k < kFrames; ++k) {
    const double te = cams->next_exposure_s();
    DOUBLES_EQUAL(k / 200.0, te, 0.0);
    cams->expose(true, ball);
    CHECK_EQUAL(0U, cams->poll(std::nextafter(te + 0.008, 0.0), out, 4));
    CHECK_EQUAL(1U, cams->poll(te + 0.008, out, 4));
    CHECK_EQUAL(static_cast<unsigned>(k), out[0].frame);
    DOUBLES_EQUAL(te, out[0].t_exposure_s, 0.0);
    for (int c = 0; c < 2; ++c) {
      if (!out[0].seen[static_cast<std::size_t>(c)]) {
        ++lost[c];
        continue;
      }
      const auto& ex = c == 0 ? *exact0 : *exact1;
      const auto& px = out[0].px[static_cast<std::size_t>(c)];
      for (const double d : {px.u - ex.u, px.v - ex.v}) {
        sum += d;
        sum2 += d * d;
        ++n;
      }
    }
  }
  const double expect = 0.02 * kFrames;
  const double sd = std::sqrt(kFrames * 0.02 * 0.98);
  const double mean = sum / n;
  const double sigma = std::sqrt(sum2 / n - mean * mean);
  std::printf("\n  cameras: lost %d and %d of %d (expected %.0f +- %.1f), noise sigma %.4f px, mean %.4f px\n", lost[0],
              lost[1], kFrames, expect, sd, sigma, mean);
  CHECK_TRUE(std::fabs(lost[0] - expect) < 4.0 * sd);
  CHECK_TRUE(std::fabs(lost[1] - expect) < 4.0 * sd);
  CHECK_TRUE(std::fabs(sigma - 0.5) < 5.0 * 0.5 / std::sqrt(2.0 * n));
  CHECK_TRUE(std::fabs(mean) < 5.0 * 0.5 / std::sqrt(static_cast<double>(n)));
}

// Nothing served, or a point outside an image, is not seen; frames are delivered in order.
TEST(Cameras, UnseenAndInOrder) {
  CameraSimParams p;
  p.dropout = 0.0;
  p.t_start_s = 1.0;
  auto cams = CameraSim::make(GameScene{}, p, 3);
  cams->expose(false, Vec3(-1.0, 0.0, 0.3));
  cams->expose(true, Vec3(-3.0, 0.0, 1.6));  // behind both cameras
  cams->expose(true, Vec3(-1.0, 0.0, 0.3));
  Detection out[8];
  CHECK_EQUAL(3U, cams->poll(1.0 + 0.010 + 0.008, out, 8));
  CHECK_FALSE(out[0].seen[0] || out[0].seen[1]);
  CHECK_FALSE(out[1].seen[0] || out[1].seen[1]);
  CHECK_TRUE(out[2].seen[0] && out[2].seen[1]);
  DOUBLES_EQUAL(1.010, out[2].t_exposure_s, 1e-15);
}

// The world stepped with the cameras: every frame time exposed with the ball's state then.
TEST(Cameras, SteppedWithTheWorld) {
  GameScene scene;
  CameraSimParams p;
  p.dropout = 0.0;
  p.sigma_px = 0.0;
  auto cams = CameraSim::make(scene, p, 3);
  BallWorld w = make_world(scene);
  const Serve s = centre_serve(scene);
  w.serve(s.initial, 0.0);
  for (int i = 1; i <= 300; ++i) {
    CHECK_TRUE(robotenis::host_sim::step_with_cameras(w, *cams, 1e-3 * i, kFarPaddle, Vec3::Zero()).ok());
  }
  CHECK_EQUAL(61U, cams->pending());  // frames 0 .. 60 at 0 .. 0.300 s
  Detection out[64];
  CHECK_EQUAL(59U, cams->poll(0.300, out, 64));
  const BallState at = robotenis::game::fly(scene.ball, s.initial, out[10].t_exposure_s, 1e-4);
  const auto px = cams->cameras()[0].project(at.p);
  DOUBLES_EQUAL(px->u, out[10].px[0].u, 1e-6);
  DOUBLES_EQUAL(px->v, out[10].px[0].v, 1e-6);
}

// The firmware's pinhole projection against the closed form: a point on the
// optical axis at the image centre; one offset along the image's right and down
// axes at f x / z and f y / z from it; the point a camera looks at from SPEC 10
// seen by both cameras.
TEST(Cameras, ProjectionClosedForm) {
  const GameScene scene;
  auto cam = robotenis::game::Camera::make(scene.cameras[0]);
  CHECK_TRUE(cam.ok());
  const Vec3 c = cam->centre();
  const Vec3 fwd = (scene.cameras[0].look_at_T - c).normalized();
  const Vec3 right = fwd.cross(Vec3::UnitZ()).normalized();
  const Vec3 down = fwd.cross(right);
  DOUBLES_EQUAL(-1.0, down.dot(Vec3::UnitZ()) / std::sqrt(1.0 - fwd.z() * fwd.z()), 1e-12);  // up is +Z
  auto on_axis = cam->project(c + 2.0 * fwd);
  DOUBLES_EQUAL(640.0, on_axis->u, 1e-9);
  DOUBLES_EQUAL(512.0, on_axis->v, 1e-9);
  auto off = cam->project(c + 2.0 * fwd + 0.1 * right - 0.05 * down);
  DOUBLES_EQUAL(640.0 + 1200.0 * 0.1 / 2.0, off->u, 1e-9);
  DOUBLES_EQUAL(512.0 - 1200.0 * 0.05 / 2.0, off->v, 1e-9);
  // Camera 1 at Y = +1 (the robot's left): a point further left appears further left in its image.
  auto left = cam->project(Vec3(-1.0, 0.3, 0.3));
  auto mid = cam->project(Vec3(-1.0, 0.0, 0.3));
  CHECK_TRUE(left->u < mid->u);
  auto behind = cam->project(c - fwd);
  CHECK_TRUE(behind.status() == Status::kOutsideWorkspace);
}

TEST_GROUP(Reach){};

// The box of paddle centres in T, and a serve at the centre of the distribution
// reachable (after its bounce); one flying far wide not.
TEST(Reach, CentreServeReachableWideNot) {
  GameScene scene;
  const Limits limits;
  const Serve s = centre_serve(scene);
  Reach r;
  CHECK_TRUE(robotenis::host_sim::reachable(scene, limits, s.initial, 0.0, &r));
  DOUBLES_EQUAL(-1.67, r.box_min_T.x(), 1e-12);
  DOUBLES_EQUAL(-1.07, r.box_max_T.x(), 1e-12);
  DOUBLES_EQUAL(-0.30, r.box_min_T.y(), 1e-12);
  DOUBLES_EQUAL(0.30, r.box_max_T.y(), 1e-12);
  DOUBLES_EQUAL(0.10, r.box_min_T.z(), 1e-12);
  DOUBLES_EQUAL(0.40, r.box_max_T.z(), 1e-12);
  CHECK_TRUE(r.t_first_s > s.flight_time_s && r.t_last_s > r.t_first_s);
  std::printf("\n  reach: centre serve inside the box %.4f .. %.4f s (bounce %.2f s)\n", r.t_first_s, r.t_last_s,
              s.flight_time_s);

  auto l = Launcher::make(scene, ServeParams{}, 1);
  auto wide = l->aim(Vec3(1.60, -0.15, 0.25), -0.6, 0.7, 0.45, 0.0, 0.0);
  CHECK_TRUE(wide.ok());
  CHECK_FALSE(robotenis::host_sim::reachable(scene, limits, wide->initial, 0.0, &r));
}

TEST_GROUP(Outcome){};

// A served ball nobody hits: serve, bounce, then miss where it reaches the floor.
TEST(Outcome, UnhitServeIsAMiss) {
  GameScene scene;
  BallWorld w = make_world(scene);
  w.serve(centre_serve(scene).initial, 0.0);
  fly_world(w, 2.0);
  CHECK_FALSE(w.alive());
  CHECK_TRUE(w.outcome() == ServeOutcome::kMiss);
  const auto& ev = w.events();
  CHECK_EQUAL(3U, ev.size());
  CHECK_TRUE(ev[0].kind == WorldEvent::kServe && ev[1].kind == WorldEvent::kBounce && ev[2].kind == WorldEvent::kMiss);
  DOUBLES_EQUAL(0.0, ev[2].p_T.z(), 1e-6);
  CHECK_TRUE(ev[2].p_T.x() < -1.37);
}

// A ball driven back by a paddle lands on the opponent's half: a return, with its landing point.
TEST(Outcome, HitBackIsAReturn) {
  GameScene scene;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(-1.3, 0.0, 0.3);
  s.v = Vec3(-4.0, 0.0, 0.0);
  w.serve(s, 0.0);
  const Vec3 c(-1.45, 0.0, 0.27);
  const Vec3 vp(0.5, 0.0, 1.0);
  for (int i = 1; i <= 1500 && w.alive(); ++i) {
    const Vec3 ci = c + 1e-3 * (i - 1) * vp;
    CHECK_TRUE(w.step(1e-3 * i, ci, vp).ok());
  }
  CHECK_TRUE(w.was_hit());
  std::printf("\n  hit back: outcome %s, landing (%.3f, %.3f)\n", robotenis::host_sim::to_string(w.outcome()),
              w.landing_T().x(), w.landing_T().y());
  CHECK_TRUE(w.outcome() == ServeOutcome::kReturn);
  const auto& ev = w.events();
  CHECK_EQUAL(3U, ev.size());
  CHECK_TRUE(ev[1].kind == WorldEvent::kHit && ev[2].kind == WorldEvent::kLandOpponent);
  CHECK_TRUE(w.landing_T().x() > 0.0 && w.landing_T().x() <= 1.37);
  DOUBLES_EQUAL(w.landing_T().x(), ev[2].p_T.x(), 0.0);
  DOUBLES_EQUAL(w.landing_t_s(), ev[2].t_s, 0.0);
  // Decided: the ball flies on without more events and is dead off the table.
  CHECK_FALSE(w.alive());
}

// Hit into the net: outcome net, the ball stopped at X = 0.
TEST(Outcome, HitIntoTheNet) {
  GameScene scene;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(-0.3, 0.0, 0.07);
  s.v = Vec3(-4.0, 0.0, 0.0);
  w.serve(s, 0.0);
  const Vec3 c(-0.45, 0.0, 0.06);
  const Vec3 vp(2.0, 0.0, -1.5);
  for (int i = 1; i <= 1500 && w.alive(); ++i) CHECK_TRUE(w.step(1e-3 * i, c + 1e-3 * (i - 1) * vp, vp).ok());
  CHECK_TRUE(w.was_hit());
  std::printf("\n  into the net: outcome %s\n", robotenis::host_sim::to_string(w.outcome()));
  CHECK_TRUE(w.outcome() == ServeOutcome::kNet);
  CHECK_TRUE(has(w, WorldEvent::kNet));
  CHECK_FALSE(has(w, WorldEvent::kMiss));
  DOUBLES_EQUAL(0.0, w.ball().p.x(), 0.0);
}

// A hit too hard passes the opponent's end line without landing: out (decided at X = 1.37).
TEST(Outcome, HitTooLongIsOut) {
  GameScene scene;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(-1.3, 0.0, 0.3);
  s.v = Vec3(-4.0, 0.0, 0.0);
  w.serve(s, 0.0);
  const Vec3 c(-1.45, 0.0, 0.27);
  const Vec3 vp(1.5, 0.0, 1.0);
  ServeOutcome at_end = ServeOutcome::kInPlay;
  for (int i = 1; i <= 2000 && w.alive(); ++i) {
    CHECK_TRUE(w.step(1e-3 * i, c + 1e-3 * (i - 1) * vp, vp).ok());
    if (w.ball().p.x() > 1.37 && at_end == ServeOutcome::kInPlay) at_end = w.outcome();
  }
  CHECK_TRUE(w.was_hit());
  CHECK_TRUE(at_end == ServeOutcome::kOut);
  CHECK_TRUE(w.outcome() == ServeOutcome::kOut);
  CHECK_FALSE(has(w, WorldEvent::kLandOpponent) || has(w, WorldEvent::kLandOwn) || has(w, WorldEvent::kMiss));
  CHECK_FALSE(w.alive());
}

// A hit driven down onto the robot's own half: land_own.
TEST(Outcome, HitDownIsLandOwn) {
  GameScene scene;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(-1.0, 0.0, 0.15);
  s.v = Vec3(-4.0, 0.0, 0.0);
  w.serve(s, 0.0);
  const Vec3 c(-1.15, 0.0, 0.24);  // level with the ball when they meet, 32 ms later
  const Vec3 vp(1.0, 0.0, -3.0);
  for (int i = 1; i <= 2000 && w.alive(); ++i) CHECK_TRUE(w.step(1e-3 * i, c + 1e-3 * (i - 1) * vp, vp).ok());
  CHECK_TRUE(w.was_hit());
  CHECK_TRUE(w.outcome() == ServeOutcome::kLandOwn);
  CHECK_TRUE(has(w, WorldEvent::kLandOwn));
}

// A second bounce before any hit loses the serve: miss at that bounce.
TEST(Outcome, SecondBounceIsAMiss) {
  GameScene scene;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(-0.3, 0.0, 0.2);
  s.v = Vec3(-1.0, 0.0, 0.0);
  w.serve(s, 0.0);
  fly_world(w, 0.8);
  const auto& ev = w.events();
  CHECK_TRUE(ev.size() >= 4);
  CHECK_TRUE(ev[1].kind == WorldEvent::kBounce && ev[2].kind == WorldEvent::kBounce && ev[3].kind == WorldEvent::kMiss);
  DOUBLES_EQUAL(ev[2].t_s, ev[3].t_s, 0.0);
  CHECK_TRUE(w.outcome() == ServeOutcome::kMiss);
}

// A ball leaving the scene's bounds is dead: a miss there, the ball stopped.
TEST(Outcome, LeavingTheScene) {
  GameScene scene;
  BallWorld w = make_world(scene);
  BallState s;
  s.p = Vec3(-1.5, 0.0, 1.0);
  s.v = Vec3(0.0, 12.0, 5.0);
  w.serve(s, 0.0);
  fly_world(w, 0.5);
  CHECK_FALSE(w.alive());
  CHECK_TRUE(w.outcome() == ServeOutcome::kMiss);
  DOUBLES_EQUAL(3.0, w.events().back().p_T.y(), 1e-6);
  DOUBLES_EQUAL(0.0, w.ball().v.norm(), 0.0);
  // Time goes on for a dead ball.
  CHECK_TRUE(w.step(0.6, kFarPaddle, Vec3::Zero()).ok());
  DOUBLES_EQUAL(0.6, w.t(), 0.0);
  CHECK_TRUE(w.step(0.5, kFarPaddle, Vec3::Zero()).status() == Status::kInvalidArgument);
}
