// The serve launcher of the simulated game (SPEC section 10): from the far end
// of the table it serves balls onto the robot's half, drawn from a
// distribution a user can change, each solved on the shared flight model
// (drag and Magnus) so that it bounces where and when it was drawn to.
#pragma once

#include <cstdint>
#include <random>

#include "core/status.hpp"
#include "game/ball.hpp"
#include "game/scene.hpp"

namespace robotenis::host_sim {

/// The serves' distribution (SPEC 10 defaults), in the table frame T. Every
/// drawn quantity is uniform in [min, max]; min == max fixes it.
struct ServeParams {
  double launcher_x_m = 1.60;
  double launcher_y_min_m = -0.15;
  double launcher_y_max_m = 0.15;
  double launcher_z_m = 0.25;
  double bounce_x_min_m = -0.9;  // the bounce point (the ball's centre at Z = radius)
  double bounce_x_max_m = -0.5;
  double bounce_y_min_m = -0.2;
  double bounce_y_max_m = 0.2;
  double flight_time_min_s = 0.35;  // from the launcher to the bounce
  double flight_time_max_s = 0.55;
  double spin_y_min_rev_s = -30.0;  // about Y (top / back spin)
  double spin_y_max_rev_s = 30.0;
  double spin_z_min_rev_s = -10.0;  // about Z (side spin)
  double spin_z_max_rev_s = 10.0;
  int max_draws = 100;        // serves drawn again (not clearing the net) before giving up
  double step_s = 0.25e-3;    // the flight's integration step for the solve
  double tolerance_m = 1e-8;  // how close to the bounce point the solve must land

  /// @retval kInvalidArgument  a non-finite field, a min above its max, a flight time or
  ///                           step <= 0, max_draws < 1 or tolerance <= 0; the error's
  ///                           `what` names the field
  Result<void> validate() const;
};

/// One serve: the ball's state at the launcher and what was drawn for it.
struct Serve {
  game::BallState initial{};     // at the launcher, at the serve's start
  Vec3 bounce_T = Vec3::Zero();  // the aimed bounce point (Z = the ball's radius)
  double flight_time_s = 0.0;    // to the bounce
  double spin_y_rev_s = 0.0;
  double spin_z_rev_s = 0.0;
  double net_clearance_m = 0.0;  // the centre's height at X = 0 above net height + radius
  int draws = 0;                 // how many draws it took (1 unless redrawn)
};

class Launcher {
 public:
  /// A launcher for `scene` drawing from `params` with the engine seeded by `seed`.
  /// @retval kInvalidArgument  game::validate(scene) or params.validate() failed (that error)
  static Result<Launcher> make(const game::GameScene& scene, const ServeParams& params, std::uint64_t seed);

  /// Draws the next serve; one that would not clear the net (or would touch the
  /// table before its bounce point) is drawn again.
  /// @retval kUnreachable  max_draws serves in a row failed the net, or the launch velocity
  ///                       did not converge (the error says which)
  Result<Serve> draw();

  /// The serve from `launcher_T` bouncing at (bounce_x, bounce_y) after `flight_time_s`
  /// with the given spin, without drawing (`draws` = 1).
  /// @retval kInvalidArgument  a non-finite input or a flight time <= 0
  /// @retval kUnreachable      the solve did not converge, the serve does not clear the net
  ///                           or touches the table before its bounce point
  Result<Serve> aim(const Vec3& launcher_T, double bounce_x_m, double bounce_y_m, double flight_time_s,
                    double spin_y_rev_s, double spin_z_rev_s) const;

  const ServeParams& params() const { return params_; }

 private:
  game::GameScene scene_{};
  ServeParams params_{};
  std::mt19937_64 engine_{};  // NOLINT(cert-msc32-c,cert-msc51-cpp): make() seeds it with the caller's seed
};

/// The launch velocity that takes a ball from `p0_T` with spin `w` to `target_T` in
/// exactly `t_s` on the flight model of `b` (Newton's method on the shot, the
/// Jacobian by finite differences), to `tolerance_m`.
/// @retval kUnreachable  no convergence in 30 iterations
Result<Vec3> solve_launch_velocity(const game::BallParams& b, const Vec3& p0_T, const Vec3& w, const Vec3& target_T,
                                   double t_s, double step_s, double tolerance_m);

}  // namespace robotenis::host_sim
