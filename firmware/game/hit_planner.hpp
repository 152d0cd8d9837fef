// The hit planner: from the predicted ball (the estimator's state in T at a
// time), where and when the paddle meets the ball and with which velocity, so
// that the return lands on the aim point (GameScene::aim_T) over the net; and
// the robot's target for it (the platform centre in B, its velocity, the time).
//
// The hit. The ball is flown forward (fly_over_table, steps of
// incoming_step_s) through its bounce on the robot's half (X < 0) up to the
// next bounce or until it has passed the reach. A point of that path is
// reachable when the paddle centre that meets it, ball centre - radius x
// normal_T, lies in the platform's workspace box shrunk by
// workspace_margin_m on each side and moved by PaddleParams::offset_B, and it
// comes at least lead_s after now. Among the reachable points the planner
// takes the one nearest in time to the ball's crossing of the preferred hit
// plane X = X_pref (the X of the ball centre when it meets the paddle at the
// ready point, plus hit_plane_offset_m, 0.20 m towards the net by default:
// nearer the net the return needs a slower paddle, 5 of 40 SPEC serves too
// fast against 10 at the ready point's plane): the crossing itself when it is
// reachable, otherwise the end of a reachable stretch next to it. Times are
// located between the samples on the cubic through their positions and
// velocities, so the hit moves continuously with the estimate (it can jump
// only when two stretches are at the same distance from the plane). A hit
// closer than lead_s moves with now: the caller keeps the plan it sent once
// the hit is that close.
//
// The paddle velocity. The paddle translates, so its normal is fixed; the
// ball after contact() with the paddle moving at v_p flies (the flight model,
// steps of return_step_s) and lands (its centre at Z = radius) at a point of
// two coordinates: two equations for three unknowns. The third rule: the
// smallest |v_p| that lands on the aim point (the least the robot has to
// give). Solved by Gauss-Newton with the minimum-norm step: each iteration
// takes the smallest v_p that lands on the aim point for the landing's
// linearisation at the current v_p (finite-difference Jacobian, 3 extra
// flights), so its fixed point lands on the aim point with v_p orthogonal to
// the solution curve (the condition of the smallest |v_p|), whatever the
// start. Warm-started from the last plan's v_p (then from rest if that
// fails); a step that lands further from the aim is halved; at most
// max_iterations each.
//
// Bounded, allocation-free, exception-free. Cost, measured with the defaults
// (tests/test_hit_planner.cpp): from a serve's launch, 3 to 5 iterations and at
// most ~2100 flight steps; re-planned as the estimate comes in (warm), 1
// iteration and at most ~900 steps. The steps cost nothing measurable in the
// landing: against a 0.1 ms flight it is off by < 0.1 um for 2 to 10 ms
// incoming steps and 2 to 20 ms return steps.
#pragma once

#include <array>
#include <cstdint>

#include "core/status.hpp"
#include "game/ball.hpp"
#include "game/scene.hpp"
#include "planning/target.hpp"

namespace robotenis::game {

// The defaults: SPEC section 10's scene and the measurements of tests/test_hit_planner.cpp.
// NOLINTBEGIN(readability-magic-numbers)
struct HitPlannerConfig {
  /// The workspace box is shrunk by this on every side before it bounds the paddle centre. [m]
  double workspace_margin_m = 0.02;
  /// The hit comes at least this long after the ball state's time. [s]
  double lead_s = 0.030;
  /// The platform's ready point (B); with hit_plane_offset_m it sets the preferred hit plane. [m]
  Vec3 ready_B{0.0, 0.0, 0.75};
  /// X of the preferred hit plane (T) from the ball centre's X at the ready point (+: towards the net). [m]
  double hit_plane_offset_m = 0.20;
  /// The step of the incoming path (fly_over_table) [s] ...
  double incoming_step_s = 0.002;
  /// ... and how far ahead of the ball state's time it is flown at most. [s]
  double horizon_s = 1.2;
  /// The step of the return flight [s] ...
  double return_step_s = 0.010;
  /// ... and how long it may fly before it lands. [s]
  double return_horizon_s = 2.0;
  /// The paddle speed a plan may ask for. [m/s]
  double max_paddle_speed_m_s = 3.5;
  /// Room inside the box for the paddle's approach to the hit and its follow-through: once a plan has
  /// a paddle velocity v, the box is shrunk on each axis by |v_i| |v| / (2 x this), the distance the
  /// platform needs to reach v_i from rest along v (0: no room kept). The controller's plan to the
  /// target (one degree-7 piece) takes more than a constant-acceleration approach. [m/s^2]
  double approach_accel_m_s2 = 150.0;
  /// The return's aim across the table follows the hit: Y_aim = aim_T.y + aim_follow_y x (Y_hit - aim_T.y),
  /// within the table less 0.1 m. The face normal has no Y component: only friction turns the ball
  /// sideways, and a ball hit off the centre line aimed back at it needs a fast sideways paddle, whose
  /// approach swings past the workspace's side (0: always the aim point; 1: straight down the table). [-]
  double aim_follow_y = 0.7;
  /// The ball centre's least height above net height + ball radius where it crosses X = 0. [m]
  double min_net_clearance_m = 0.03;
  /// Converged when the predicted landing is this close to the aim point ... [m]
  double landing_tolerance_m = 5e-4;
  /// ... and the last Gauss-Newton step changed v_p by less than this. [m/s]
  double velocity_tolerance_m_s = 2e-3;
  int max_iterations = 12;
  /// The paddle-velocity increment of the finite-difference Jacobian. [m/s]
  double jacobian_step_m_s = 1e-3;

  /// @retval kInvalidArgument  a field not finite or out of its domain (`what` names it)
  Result<void> validate() const;
};
// NOLINTEND(readability-magic-numbers)

/// Incoming samples kept after the bounce (the path through the reach is ~100 of 2 ms).
inline constexpr int kHitPlannerSamples = 512;
/// Reachable stretches of the path kept.
inline constexpr int kHitPlannerStretches = 8;

/// Why plan() refused. The Error's `what` says the same in words.
enum class HitRefusal : std::uint8_t {
  kNone = 0,
  kNotConfigured,     // configure() has not succeeded (kNotReady)
  kInvalidBall,       // a number that is not finite in the ball state or the time (kInvalidArgument)
  kNoBounce,          // the path has no bounce on the robot's half before the horizon (kOutsideWorkspace)
  kNoReachablePoint,  // no point after the bounce and lead_s from now puts the paddle in the box (kOutsideWorkspace)
  kNoLanding,         // a return flight did not come down within return_horizon_s (kTimeout)
  kNotConverged,      // Gauss-Newton did not reach the tolerances in max_iterations (kTimeout)
  kSingular,          // the landing does not depend on the paddle velocity (kNearSingular)
  kTooFast,           // |v_p| above max_paddle_speed_m_s (kDriveLimit)
  kNet,               // the return does not clear the net by min_net_clearance_m (kOutsideWorkspace)
};
/// How many HitRefusal values there are.
inline constexpr std::size_t kHitRefusals = static_cast<std::size_t>(HitRefusal::kNet) + 1;

/// A short, stable, lower-case name of a refusal ("no reachable point").
const char* to_string(HitRefusal r);

struct HitPlan {
  double t_hit_s = 0.0;                     // the contact's time (the ball state's clock) [s]
  BallState ball_at_hit{};                  // the ball just before the contact (T)
  BallState ball_after_hit{};               // ... and just after it
  Vec3 paddle_centre_T = Vec3::Zero();      // [m]
  Vec3 paddle_velocity_T = Vec3::Zero();    // [m/s]
  Vec3 platform_B = Vec3::Zero();           // the platform centre at the hit (B) [m]
  Vec3 platform_velocity_B = Vec3::Zero();  // [m/s]
  Vec3 landing_T = Vec3::Zero();            // the predicted landing point (ball centre at Z = radius) [m]
  double t_landing_s = 0.0;                 // its time [s]
  double net_clearance_m = 0.0;             // ball centre above net height + radius at X = 0 [m]
  double t_bounce_s = 0.0;                  // the bounce on the robot's half [s]
  int iterations = 0;                       // Gauss-Newton iterations (Jacobians evaluated)
  int flight_steps = 0;                     // flight_step calls the plan cost (fly_over_table's counted)
};

/// The controller's target for a plan: the platform at plan.platform_B with
/// plan.platform_velocity_B at `t_arrive_motion_s`, the hit time the caller has
/// mapped to the motion clock. Returns the request with `id`.
TargetRequest make_target(const HitPlan& plan, std::uint32_t id, double t_arrive_motion_s);

class HitPlanner {
 public:
  /// Takes the scene (ball, table, paddle, frames, aim point) and the
  /// platform's workspace box in B (RobotParams::limits.workspace_min_m / _max_m).
  /// Forgets the last plan.
  /// @retval kInvalidArgument  the config fails validate(); the box, shrunk by the margin, is empty or not finite;
  ///                           the aim point is not on the opponent's half; the preferred hit plane lies outside
  ///                           the box's X range; the horizon needs more than kHitPlannerSamples samples
  Result<void> configure(const GameScene& scene, const Vec3& workspace_min_B, const Vec3& workspace_max_B,
                         const HitPlannerConfig& config);

  /// Plans the hit for the ball state `ball` (T) at time `t_s`. The ball has
  /// bounced on the robot's half when its path shows the bounce, or when the
  /// last plan's bounce is at most 20 ms after t_s (so a state estimated after
  /// the bounce keeps its plan). Returns the plan, or (last_refusal() says which):
  /// @retval kNotReady         not configured
  /// @retval kInvalidArgument  a number of `ball` or `t_s` not finite
  /// @retval kOutsideWorkspace no bounce on the robot's half; no reachable point; the net not cleared
  /// @retval kTimeout          no landing within the return horizon; not converged
  /// @retval kNearSingular     the landing does not depend on the paddle velocity
  /// @retval kDriveLimit       the paddle speed above the limit (`value`, `limit`)
  Result<HitPlan> plan(const BallState& ball, double t_s);

  /// As plan(ball, t_s), saying whether the ball has already bounced on the robot's half (at `t_bounce_s`).
  Result<HitPlan> plan(const BallState& ball, double t_s, bool bounced, double t_bounce_s);

  /// Forgets the last plan (its v_p warm start, its bounce): for a new serve.
  void reset();

  HitRefusal last_refusal() const { return refusal_; }
  /// The box the ball centre must be in at the hit (T): the paddle centres' box moved by radius x normal.
  const Vec3& ball_box_min_T() const { return ball_lo_; }
  const Vec3& ball_box_max_T() const { return ball_hi_; }
  /// The paddle face's normal in T.
  const Vec3& normal_T() const { return normal_T_; }
  /// X of the preferred hit plane (T). [m]
  double hit_plane_x_T() const { return x_pref_; }

 private:
  struct Landing {
    bool landed = false;
    bool crossed_net = false;
    Vec3 p = Vec3::Zero();
    double t_s = 0.0;
    double clearance_m = 0.0;
  };

  enum class Solve : std::uint8_t { kConverged, kNotConverged, kNoLanding, kSingular };
  /// Gauss-Newton from `v` (updated); `g`, `landing` the landing of the final v.
  /// The landing point (X, Y) the return of a ball hit at `at_hit` is aimed at (aim_follow_y).
  Eigen::Vector2d aim_for(const BallState& at_hit) const;
  Solve solve(const BallState& at_hit, Vec3& v, Eigen::Vector2d& g, Landing& landing, int& iterations,
              int& steps) const;
  /// The refusal of a solve that did not converge (`miss`: the last landing from the aim).
  Error solve_error(Solve solved, const Eigen::Vector2d& miss);
  Result<HitPlan> plan_impl(const BallState& ball, double t_s, bool bounced, double t_bounce_s);
  Error refuse(HitRefusal why, Status code, const char* what, double value, double limit);
  void push(double t_s, const BallState& s);
  /// Flies the incoming path from (ball, t_s) and keeps the samples after the bounce.
  bool sample_path(const BallState& ball, double t_s, bool bounced, double& t_bounce_s, int& steps);
  /// Chooses the hit time among the reachable stretches; false if there is none.
  bool choose_hit(double t_min_s, double& t_hit_s) const;
  /// The reachable stretches [from, to] of the samples, cut to start at t_min_s; returns their count.
  int stretches(double t_min_s, std::array<double, kHitPlannerStretches>& from,
                std::array<double, kHitPlannerStretches>& to) const;
  /// When the ball crosses the preferred plane: -inf if it starts past it, +inf if it never gets there.
  double plane_crossing() const;
  /// The plan's fields from the hit and the paddle velocity solved for it.
  HitPlan fill(double t_hit_s, const BallState& at_hit, const Vec3& v, const Landing& landing, double t_bounce_s) const;
  BallState state_at(double t_s, int& steps) const;
  Landing fly_return(const BallState& after, int& steps) const;
  /// The landing (X, Y) for paddle velocity v; false if the ball does not land.
  bool landing_xy(const BallState& at_hit, const Vec3& v, Eigen::Vector2d& xy, Landing* full, int& steps) const;

  GameScene scene_{};
  HitPlannerConfig config_{};
  bool configured_ = false;
  Vec3 normal_T_ = Vec3::UnitX();
  Vec3 ball_lo_ = Vec3::Zero();
  Vec3 ball_hi_ = Vec3::Zero();
  double x_pref_ = 0.0;
  int bounce_cost_ = 0;  // flight_step calls of a bounce in fly_over_table

  std::array<double, kHitPlannerSamples> t_{};
  std::array<BallState, kHitPlannerSamples> s_{};
  int n_ = 0;

  bool have_last_ = false;
  Vec3 last_v_ = Vec3::Zero();
  Vec3 room_ = Vec3::Zero();  // the approach room of the plan being made (per axis, T)
  bool have_bounce_ = false;
  double last_bounce_s_ = 0.0;
  HitRefusal refusal_ = HitRefusal::kNone;
};

}  // namespace robotenis::game
