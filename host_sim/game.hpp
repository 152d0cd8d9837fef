// The game in the simulation (`robotenis play`): serves from the launcher, the
// ball's truth and the two cameras (host_sim/world), the firmware's player
// (estimator and hit planner, tasks of the controller's scheduler, exactly as
// on the board) and the controller in the target mode against the simulated
// robot, in lock step, serve after serve. The paddle is where the simulated
// robot's platform is (the plant's truth), not where the controller wants it.
//
// Each serve: launched when the robot rests at its ready point, it ends when
// the ball is dead (at the net, on the floor, out of the scene) and the robot
// rests at the ready point again. Measured on the truth: whether the serve was
// reachable (SPEC 10), the hit and its offset on the paddle, the return's
// landing point against the aim point, and the error of the player's
// prediction of the ball at the hit time, made 0..300 ms before it.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "game/player.hpp"
#include "game/scene.hpp"
#include "host_sim/simulation.hpp"
#include "host_sim/world/ball_world.hpp"
#include "host_sim/world/cameras.hpp"
#include "host_sim/world/serve.hpp"

namespace robotenis::host_sim {

struct PlayOptions {
  SimOptions sim{};  // the controller, the plant, the bus (sim's options)
  game::GameScene scene{};
  ServeParams serve{};
  CameraSimParams cameras = CameraSimParams::from_scene(game::GameScene{});
  BallWorldParams world{};
  game::PlayerConfig player{};
  int serves = 10;
  std::uint64_t seed = 1;
  Vec3 ready_m = Vec3(0.0, 0.0, 0.75);  // base frame B
  /// The robot rests this long at the ready point before each serve. [s]
  double rest_before_serve_s = 0.2;
  /// A serve ends this long after its outcome is decided (the ball may fly on), or when the ball is dead. [s]
  double after_outcome_s = 0.2;
  /// A serve not over after this long is ended (its outcome as it stands). [s]
  double serve_timeout_s = 5.0;
  bool record_log = true;
};

/// One row of the play log (one a control tick), in the table frame.
struct PlayLogRow {
  double t_s = 0.0;              // motion clock
  std::array<double, 9> ball{};  // x, y, z, vx, vy, vz, wx, wy, wz (truth)
  bool est_valid = false;
  std::array<double, 3> est{};     // the player's estimate of the ball's centre at t
  std::array<double, 3> paddle{};  // the paddle's centre (the simulated robot's)
  int serve = 0;                   // 1-based, 0 before the first
  const char* event = "";          // serve, bounce, hit, land_opponent, land_own, net, miss, or ""
};

struct ServeResult {
  int serve = 0;
  bool reachable = false;
  /// "return", or the miss's cause: late, missed, net, out, unreachable, rejected.
  std::string outcome;
  bool hit = false;
  double hit_t_s = 0.0;
  double hit_offset_mm = 0.0;
  bool landed = false;
  std::array<double, 2> landing{};    // X, Y of the return's first contact with the opponent's half
  double landing_error_mm = 0.0;      // from the aim point (X, Y)
  double prediction_error_mm = -1.0;  // the player's prediction of the hit made 100 ms before (-1: none)
  std::uint32_t targets_sent = 0, targets_accepted = 0, targets_rejected = 0;
};

struct Spread {
  double median = 0.0, p95 = 0.0;
  std::size_t n = 0;
};

struct LeadError {
  int lead_ms = 0;
  Spread error_mm{};
};

struct PlaySummary {
  SimSummary sim{};  // the controller's side: torques, saturation, overruns, real-time factor, tasks
  int serves = 0, reachable = 0, hits = 0, returns = 0;
  double return_rate = 0.0;  // returns / reachable
  int late = 0, missed = 0, net = 0, out = 0, unreachable = 0, rejected = 0;
  Spread prediction_error_mm{}, hit_offset_mm{}, landing_error_mm{};
  std::vector<LeadError> prediction_error_by_lead;  // leads 0..300 ms every 20 ms
  double estimator_us_max = 0.0;                    // the player's `ball` task, longest run
  double planner_us_max = 0.0;                      // its `hit` task
  std::vector<ServeResult> serve_results;
  game::PlayerCounters player{};
  /// Detections the player's inbox had no room for (lost before the estimator saw them).
  std::uint64_t detections_dropped = 0;
  /// The controller's rejections of the player's targets, by TargetRejection.
  std::array<std::uint64_t, 12> target_rejections{};
};

/// Plays `options.serves` serves. The log, if given, gets a row a tick from the
/// first serve on.
/// @retval a configuration error (the scene's, the serve distribution's, the
///         cameras', the player's, the controller's, the ready point's)
Result<void> run_play(const RobotParams& params, const PlayOptions& options, PlaySummary& summary,
                      std::vector<PlayLogRow>* log);

/// The play log as CSV (the columns of PlayLogRow).
Result<void> write_play_log_csv(const std::string& path, const std::vector<PlayLogRow>& log);

}  // namespace robotenis::host_sim
