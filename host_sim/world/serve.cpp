#include "host_sim/world/serve.hpp"

#include <cmath>

#include <Eigen/LU>

#include "host_sim/world/random.hpp"

namespace robotenis::host_sim {

namespace {

constexpr double kTwoPi = 6.283185307179586;

Error bad(const char* field, double value) { return Error{Status::kInvalidArgument, 0, field, value, 0.0, 0}; }

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

}  // namespace

Result<void> ServeParams::validate() const {
  const struct {
    const char* name;
    double v;
  } all[] = {{"serve.launcher_x_m is not finite", launcher_x_m},
             {"serve.launcher_y_min_m is not finite", launcher_y_min_m},
             {"serve.launcher_y_max_m is not finite", launcher_y_max_m},
             {"serve.launcher_z_m is not finite", launcher_z_m},
             {"serve.bounce_x_min_m is not finite", bounce_x_min_m},
             {"serve.bounce_x_max_m is not finite", bounce_x_max_m},
             {"serve.bounce_y_min_m is not finite", bounce_y_min_m},
             {"serve.bounce_y_max_m is not finite", bounce_y_max_m},
             {"serve.flight_time_min_s is not finite", flight_time_min_s},
             {"serve.flight_time_max_s is not finite", flight_time_max_s},
             {"serve.spin_y_min_rev_s is not finite", spin_y_min_rev_s},
             {"serve.spin_y_max_rev_s is not finite", spin_y_max_rev_s},
             {"serve.spin_z_min_rev_s is not finite", spin_z_min_rev_s},
             {"serve.spin_z_max_rev_s is not finite", spin_z_max_rev_s},
             {"serve.step_s is not finite", step_s},
             {"serve.tolerance_m is not finite", tolerance_m}};
  for (const auto& f : all) {
    if (!std::isfinite(f.v)) return bad(f.name, f.v);
  }
  const struct {
    const char* name;
    double lo, hi;
  } ranges[] = {{"serve.launcher_y_min_m above serve.launcher_y_max_m", launcher_y_min_m, launcher_y_max_m},
                {"serve.bounce_x_min_m above serve.bounce_x_max_m", bounce_x_min_m, bounce_x_max_m},
                {"serve.bounce_y_min_m above serve.bounce_y_max_m", bounce_y_min_m, bounce_y_max_m},
                {"serve.flight_time_min_s above serve.flight_time_max_s", flight_time_min_s, flight_time_max_s},
                {"serve.spin_y_min_rev_s above serve.spin_y_max_rev_s", spin_y_min_rev_s, spin_y_max_rev_s},
                {"serve.spin_z_min_rev_s above serve.spin_z_max_rev_s", spin_z_min_rev_s, spin_z_max_rev_s}};
  for (const auto& r : ranges) {
    if (r.lo > r.hi) return Error{Status::kInvalidArgument, 0, r.name, r.lo, r.hi, 0};
  }
  if (!(flight_time_min_s > 0.0)) return bad("serve.flight_time_min_s must be > 0", flight_time_min_s);
  if (!(step_s > 0.0)) return bad("serve.step_s must be > 0", step_s);
  if (!(tolerance_m > 0.0)) return bad("serve.tolerance_m must be > 0", tolerance_m);
  if (max_draws < 1) return bad("serve.max_draws must be >= 1", static_cast<double>(max_draws));
  return {};
}

Result<Vec3> solve_launch_velocity(const game::BallParams& b, const Vec3& p0_T, const Vec3& w, const Vec3& target_T,
                                   double t_s, double step_s, double tolerance_m) {
  const auto land = [&](const Vec3& v) {
    game::BallState s;
    s.p = p0_T;
    s.v = v;
    s.w = w;
    return game::fly(b, s, t_s, step_s).p;
  };
  // The vacuum parabola's launch velocity starts the iteration.
  Vec3 v = (target_T - p0_T) / t_s + Vec3(0.0, 0.0, 0.5 * b.gravity_mps2 * t_s);
  constexpr double kEps = 1e-6;  // [m/s], the finite-difference increment
  Vec3 miss = land(v) - target_T;
  for (int it = 0; it < 30; ++it) {
    if (miss.norm() <= tolerance_m) return v;
    Mat3 jac;
    for (int j = 0; j < 3; ++j) {
      Vec3 dv = v;
      dv[j] += kEps;
      jac.col(j) = (land(dv) - target_T - miss) / kEps;
    }
    v -= jac.partialPivLu().solve(miss);
    miss = land(v) - target_T;
  }
  if (miss.norm() <= tolerance_m) return v;
  return Error{
      Status::kUnreachable, 0,           "serve: the launch velocity did not converge (miss at the bounce) [m]",
      miss.norm(),          tolerance_m, 0};
}

Result<Launcher> Launcher::make(const game::GameScene& scene, const ServeParams& params, std::uint64_t seed) {
  ROBOTENIS_TRY(game::validate(scene));
  ROBOTENIS_TRY(params.validate());
  Launcher l;
  l.scene_ = scene;
  l.params_ = params;
  l.engine_.seed(seed);
  return l;
}

Result<Serve> Launcher::aim(const Vec3& launcher_T, double bounce_x_m, double bounce_y_m, double flight_time_s,
                            double spin_y_rev_s, double spin_z_rev_s) const {
  if (!finite(launcher_T) || !std::isfinite(bounce_x_m) || !std::isfinite(bounce_y_m) || !std::isfinite(spin_y_rev_s) ||
      !std::isfinite(spin_z_rev_s)) {
    return make_error(Status::kInvalidArgument, "serve: a non-finite launcher point, bounce point or spin");
  }
  if (!(flight_time_s > 0.0) || !std::isfinite(flight_time_s))
    return bad("serve: flight time must be > 0", flight_time_s);
  const game::BallParams& b = scene_.ball;
  Serve s;
  s.bounce_T = Vec3(bounce_x_m, bounce_y_m, b.radius_m);
  s.flight_time_s = flight_time_s;
  s.spin_y_rev_s = spin_y_rev_s;
  s.spin_z_rev_s = spin_z_rev_s;
  s.draws = 1;
  s.initial.p = launcher_T;
  s.initial.w = Vec3(0.0, kTwoPi * spin_y_rev_s, kTwoPi * spin_z_rev_s);
  ROBOTENIS_ASSIGN_OR_RETURN(s.initial.v, solve_launch_velocity(b, launcher_T, s.initial.w, s.bounce_T, flight_time_s,
                                                                params_.step_s, params_.tolerance_m));
  // The net: the centre's height where it crosses X = 0.
  const double net_top = scene_.table.net_height_m + b.radius_m;
  game::BallState x = s.initial;
  bool crossed = false;
  const double side = launcher_T.x() > 0.0 ? 1.0 : -1.0;
  (void)game::fly_until(
      b, x, flight_time_s, params_.step_s, [side](const game::BallState& q) { return side * q.p.x(); }, crossed);
  if (crossed) {
    s.net_clearance_m = x.p.z() - net_top;
    if (!(s.net_clearance_m > 0.0)) {
      return Error{
          Status::kUnreachable, 0, "serve: does not clear the net (centre height at X = 0) [m]", x.p.z(), net_top, 0};
    }
  }
  // No earlier contact with the table than the aimed bounce.
  x = s.initial;
  bool touched = false;
  const game::TableParams& table = scene_.table;
  const double r = b.radius_m;
  const double t_touch = game::fly_until(
      b, x, flight_time_s + 0.01, params_.step_s,
      [&table, r](const game::BallState& q) { return game::over_table(table, q.p) ? q.p.z() - r : 1.0; }, touched);
  if (!touched || std::fabs(t_touch - flight_time_s) > 1e-6) {
    return Error{Status::kUnreachable, 0, "serve: touches the table away from its bounce point (time) [s]", t_touch,
                 flight_time_s,        0};
  }
  return s;
}

Result<Serve> Launcher::draw() {
  const ServeParams& p = params_;
  Error last{};
  for (int d = 1; d <= p.max_draws; ++d) {
    // A fixed order of draws, whatever happens to each serve.
    const double ly = uniform(engine_, p.launcher_y_min_m, p.launcher_y_max_m);
    const double bx = uniform(engine_, p.bounce_x_min_m, p.bounce_x_max_m);
    const double by = uniform(engine_, p.bounce_y_min_m, p.bounce_y_max_m);
    const double t = uniform(engine_, p.flight_time_min_s, p.flight_time_max_s);
    const double sy = uniform(engine_, p.spin_y_min_rev_s, p.spin_y_max_rev_s);
    const double sz = uniform(engine_, p.spin_z_min_rev_s, p.spin_z_max_rev_s);
    Result<Serve> s = aim(Vec3(p.launcher_x_m, ly, p.launcher_z_m), bx, by, t, sy, sz);
    if (s.ok()) {
      s->draws = d;
      return s;
    }
    last = s.error();
  }
  return with_context(last, "serve: %d draws in a row failed", p.max_draws);
}

}  // namespace robotenis::host_sim
