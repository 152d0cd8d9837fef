// The ball's truth in the simulated game (SPEC section 10): its state and time,
// stepped one control period at a time on the shared flight model at a fine
// step, with every contact found to the instant (bisection to 1e-9 s): the
// table's bounces, the net, the paddle (a disc moving with the platform), the
// floor and the scene's bounds; the game's events with their times, and the
// serve's outcome. Also whether a serve is reachable by the robot at all.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/status.hpp"
#include "game/ball.hpp"
#include "game/scene.hpp"
#include "params/robot_params.hpp"

namespace robotenis::host_sim {

/// The game's events (the play log's `event` column).
enum class WorldEvent : std::uint8_t { kServe, kBounce, kHit, kLandOpponent, kLandOwn, kNet, kMiss };
/// "serve", "bounce", "hit", "land_opponent", "land_own", "net", "miss".
const char* to_string(WorldEvent e);

struct WorldEventRecord {
  WorldEvent kind = WorldEvent::kServe;
  double t_s = 0.0;
  Vec3 p_T = Vec3::Zero();  // the ball's centre then
};

/// A serve's outcome: in play until decided; after a hit return, net, out or
/// land_own; a ball dead without a hit is a miss.
enum class ServeOutcome : std::uint8_t { kInPlay, kReturn, kNet, kOut, kLandOwn, kMiss };
/// "in_play", "return", "net", "out", "land_own", "miss".
const char* to_string(ServeOutcome o);

struct BallWorldParams {
  double step_s = 0.25e-3;           // the flight's integration step (at most)
  double scene_half_length_m = 4.0;  // the ball leaves the scene past |X| = this
  double scene_half_width_m = 3.0;   // ... or |Y| = this
  double scene_height_m = 6.0;       // ... or Z = this
  /// @retval kInvalidArgument  a step not in (0, 0.01] s or a scene bound that does not
  ///                           contain the table (the error names the field)
  Result<void> validate() const;
};

/// The ball world. Between serves (and once the ball is dead: stopped at the
/// net, on the floor or out of the scene) its time advances and the ball stays.
/// After the outcome is decided the ball flies on, bouncing on the table, with
/// no more events and no paddle, until it is dead.
class BallWorld {
 public:
  /// @retval kInvalidArgument  game::validate(scene) or params.validate() failed (that error)
  static Result<BallWorld> make(const game::GameScene& scene, const BallWorldParams& params = {});

  /// Puts a served ball at `s` (e.g. Serve::initial) at time `t_s`: clears the
  /// serve's events and outcome and records the serve event.
  void serve(const game::BallState& s, double t_s);

  /// Advances to `t_end`. The paddle's centre is `paddle_centre_T` at the world's
  /// current time t() and moves at `paddle_velocity_T` (its contact velocity)
  /// until t_end. Returns the number of events this step added (the last ones of events()).
  /// @retval kInvalidArgument  t_end before t() or not finite, or a non-finite paddle
  Result<int> step(double t_end, const Vec3& paddle_centre_T, const Vec3& paddle_velocity_T);

  double t() const { return t_; }
  const game::BallState& ball() const { return ball_; }
  bool served() const { return served_; }
  /// The ball moves (served and not dead).
  bool alive() const { return alive_; }
  ServeOutcome outcome() const { return outcome_; }
  /// The serve's events so far, in time order.
  const std::vector<WorldEventRecord>& events() const { return events_; }

  bool was_hit() const { return hit_; }
  double hit_t_s() const { return hit_t_s_; }
  /// The ball centre's in-plane distance from the paddle centre at the hit. [m]
  double hit_offset_m() const { return hit_offset_m_; }
  /// The ball's velocity just after the hit.
  const Vec3& hit_velocity_T() const { return hit_v_; }
  bool landed_opponent() const { return landed_; }
  /// Where a return first touched the opponent's half (the centre's X, Y).
  const Vec3& landing_T() const { return landing_T_; }
  double landing_t_s() const { return landing_t_s_; }
  /// Table contacts since the serve.
  int bounces() const { return bounces_; }
  /// The paddle face's unit normal in T.
  const Vec3& paddle_normal_T() const { return normal_T_; }

 private:
  enum Gap : int { kTable = 0, kNetPlane, kPaddle, kFloor, kScene, kTableEnd, kGaps };
  double gap(int k, const game::BallState& s, double t) const;
  void on_event(int k);
  void record(WorldEvent e);
  void decide(ServeOutcome o);
  void stop();

  game::GameScene scene_{};
  BallWorldParams params_{};
  Vec3 normal_T_ = Vec3::UnitX();
  game::BallState ball_{};
  double t_ = 0.0;
  bool served_ = false;
  bool alive_ = false;
  ServeOutcome outcome_ = ServeOutcome::kInPlay;
  std::vector<WorldEventRecord> events_;
  int bounces_ = 0;
  bool hit_ = false;
  double hit_t_s_ = 0.0;
  double hit_offset_m_ = 0.0;
  Vec3 hit_v_ = Vec3::Zero();
  bool landed_ = false;
  Vec3 landing_T_ = Vec3::Zero();
  double landing_t_s_ = 0.0;
  // The paddle over the current step: its centre at step_t0_, its velocity.
  Vec3 paddle_c_ = Vec3(1e3, 1e3, 1e3);
  Vec3 paddle_v_ = Vec3::Zero();
  double step_t0_ = 0.0;
  double net_side_ = 0.0;  // the side of the net the current sub-step starts on
};

/// Whether a serve is reachable (SPEC 10): the true path from `s` (at t_s) without
/// the robot, after its first bounce and before it falls back below Z = 0.05 or
/// passes X = -1.9, comes within the box of paddle-centre positions (the workspace
/// box of `limits` in B plus the paddle offset, in T).
struct Reach {
  bool reachable = false;
  double t_first_s = 0.0;  // the earliest time the ball's centre is inside the box
  double t_last_s = 0.0;   // the latest
  Vec3 box_min_T = Vec3::Zero();
  Vec3 box_max_T = Vec3::Zero();
};

/// The path sampled every `sample_s` (the times to that resolution) on the flight
/// model at steps of `sample_s`, with the table's bounces. Returns whether it is reachable;
/// `out`, if given, receives the times and the box.
bool reachable(const game::GameScene& scene, const Limits& limits, const game::BallState& s, double t_s,
               Reach* out = nullptr, double sample_s = 1e-4);

}  // namespace robotenis::host_sim
