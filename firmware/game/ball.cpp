#include "game/ball.hpp"

#include <Eigen/Geometry>  // cross(), which Eigen/Core only declares
#include <cmath>

#include <Eigen/Geometry>

namespace robotenis::game {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Derivative {
  Vec3 dp, dv;
};

Derivative derivative(const BallParams& b, const Vec3& v, const Vec3& w) { return {v, ball_acceleration(b, v, w)}; }

}  // namespace

Vec3 ball_acceleration(const BallParams& b, const Vec3& v, const Vec3& w) {
  const double area = kPi * b.radius_m * b.radius_m;
  const double q = 0.5 * b.air_density_kg_m3 * area / b.mass_kg;  // per unit mass
  const Vec3 drag = -q * b.drag_coefficient * v.norm() * v;
  const Vec3 magnus = q * b.lift_coefficient * b.radius_m * w.cross(v);
  return drag + magnus + Vec3(0.0, 0.0, -b.gravity_mps2);
}

BallState flight_step(const BallParams& b, const BallState& s, double dt) {
  // The spin is constant in flight: the state that moves is (p, v).
  const Derivative k1 = derivative(b, s.v, s.w);
  const Derivative k2 = derivative(b, s.v + 0.5 * dt * k1.dv, s.w);
  const Derivative k3 = derivative(b, s.v + 0.5 * dt * k2.dv, s.w);
  const Derivative k4 = derivative(b, s.v + dt * k3.dv, s.w);
  constexpr double kSixth = 1.0 / 6.0;  // the classical weights 1, 2, 2, 1 over 6
  BallState out = s;
  out.p = s.p + dt * kSixth * (k1.dp + 2.0 * k2.dp + 2.0 * k3.dp + k4.dp);
  out.v = s.v + dt * kSixth * (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv);
  return out;
}

BallState fly(const BallParams& b, const BallState& s, double dt, double max_step_s) {
  BallState x = s;
  if (!(dt > 0.0) || !(max_step_s > 0.0)) return x;
  const double n = std::ceil(dt / max_step_s);
  const int steps = n < 1.0 ? 1 : static_cast<int>(n);
  const double h = dt / static_cast<double>(steps);
  for (int i = 0; i < steps; ++i) x = flight_step(b, x, h);
  return x;
}

ContactOutcome contact(const BallParams& b, const BallState& in, const Vec3& n, const Vec3& surface_v,
                       const ContactParams& c) {
  ContactOutcome r;
  r.out = in;
  const Vec3 rel = in.v - surface_v;
  const double vn = rel.dot(n);
  if (vn >= 0.0) return r;
  const double m = b.mass_kg;
  const double radius = b.radius_m;
  const double inertia = b.inertia_factor * m * radius * radius;
  const double jn = -(1.0 + c.restitution) * m * vn;  // > 0, along n
  // The contact point's velocity relative to the surface: centre velocity plus w x (-r n).
  const Vec3 slip_full = rel + in.w.cross(-radius * n);
  const Vec3 slip = slip_full - slip_full.dot(n) * n;
  // A tangential impulse J changes the slip by J (1/m + r^2/I).
  const double compliance = 1.0 / m + radius * radius / inertia;
  Vec3 jt = -slip / compliance;  // what stops the slip
  const double limit = c.friction * jn;
  r.rolling = true;
  if (jt.norm() > limit) {
    const double s = slip.norm();
    jt = s > 0.0 ? Vec3(-limit * slip / s) : Vec3(Vec3::Zero());
    r.rolling = false;
  }
  r.out.v = in.v + (jn * n + jt) / m;
  r.out.w = in.w + (-radius * n).cross(jt) / inertia;
  r.normal_impulse_Ns = jn;
  return r;
}

bool over_table(const TableParams& t, const Vec3& p) {
  return std::fabs(p.x()) <= 0.5 * t.length_m && std::fabs(p.y()) <= 0.5 * t.width_m;
}

BallState fly_over_table(const GameScene& scene, const BallState& s, double dt, double max_step_s, int* bounces,
                         double* bounced_at_s) {
  BallState x = s;
  const double r = scene.ball.radius_m;
  const auto gap = [&scene, r](const BallState& b) {
    return over_table(scene.table, b.p) ? b.p.z() - r : 1.0;  // the table's surface only where the table is
  };
  double flown = 0.0;
  // A bounded number of contacts: a ball that keeps bouncing has come to rest on the table.
  for (int contacts = 0; flown < dt && contacts < 64; ++contacts) {
    bool hit = false;
    flown += fly_until(scene.ball, x, dt - flown, max_step_s, gap, hit);
    if (!hit) break;
    x = contact(scene.ball, x, Vec3::UnitZ(), Vec3::Zero(), scene.table.contact).out;
    if (bounces != nullptr) ++*bounces;
    if (bounced_at_s != nullptr && contacts == 0) *bounced_at_s = flown;
  }
  return x;
}

}  // namespace robotenis::game
