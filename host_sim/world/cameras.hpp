// The simulated cameras of the game (SPEC section 10): the scene's two
// synchronised cameras expose at their frame rate; each detection is the
// ball's projection plus Gaussian pixel noise, lost with a probability
// (independently per camera) or where the projection fails, and is delivered
// a latency after its exposure with the exposure's time stamp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <random>

#include "core/status.hpp"
#include "game/camera.hpp"
#include "game/detection.hpp"
#include "game/scene.hpp"

namespace robotenis::host_sim {

class BallWorld;

struct CameraSimParams {
  double rate_hz = 200.0;    // frame times t_start + k / rate
  double sigma_px = 0.5;     // the noise on u and v
  double dropout = 0.02;     // the probability a camera loses the ball in a frame
  double latency_s = 0.008;  // from the exposure to the delivery
  double t_start_s = 0.0;    // frame 0's exposure
  /// The defaults with the scene's camera_rate_hz and camera_sigma_px.
  static CameraSimParams from_scene(const game::GameScene& scene) {
    CameraSimParams p;
    p.rate_hz = scene.camera_rate_hz;
    p.sigma_px = scene.camera_sigma_px;
    return p;
  }
  /// @retval kInvalidArgument  rate not > 0, sigma < 0, dropout outside [0, 1], latency < 0,
  ///                           or a non-finite field (the error names it)
  Result<void> validate() const;
};

class CameraSim {
 public:
  /// The cameras of `scene` (scene.cameras) at `params`' rate, noise, dropouts and
  /// latency (CameraSimParams::from_scene takes the scene's rate and sigma), the noise
  /// and dropouts drawn from an engine seeded by `seed`.
  /// @retval kInvalidArgument  game::validate(scene) or params.validate() failed (that
  ///                           error), or a camera of the scene is invalid
  static Result<CameraSim> make(const game::GameScene& scene, const CameraSimParams& params, std::uint64_t seed);

  /// The next frame's exposure time.
  double next_exposure_s() const;
  /// Takes the next frame with the ball at `ball_T` (`ball_present` false: nothing
  /// to see, both cameras miss). Call it at next_exposure_s() with the ball's state then.
  void expose(bool ball_present, const Vec3& ball_T);
  /// Up to `max` detections delivered by `t_now` (exposure + latency <= t_now), oldest
  /// first, into `out`. Returns how many.
  std::size_t poll(double t_now, game::Detection* out, std::size_t max);
  /// Detections taken and not yet polled.
  std::size_t pending() const { return pending_.size(); }

  const std::array<game::Camera, 2>& cameras() const { return cameras_; }
  const CameraSimParams& params() const { return params_; }

 private:
  CameraSimParams params_{};
  std::array<game::Camera, 2> cameras_{};
  std::mt19937_64 engine_{};  // NOLINT(cert-msc32-c,cert-msc51-cpp): make() seeds it with the caller's seed
  std::uint32_t frame_ = 0;
  std::deque<game::Detection> pending_;
};

/// Steps `world` to `t_end` (the paddle as in BallWorld::step: its centre at
/// world.t() moving at `paddle_velocity_T`), exposing `cams` at every frame time
/// on the way with the ball's true state then (present while it is alive: a dead
/// ball, at rest at the net, on the floor or gone, is not seen).
/// Returns the number of world events added.
/// @retval kInvalidArgument  as BallWorld::step
Result<int> step_with_cameras(BallWorld& world, CameraSim& cams, double t_end, const Vec3& paddle_centre_T,
                              const Vec3& paddle_velocity_T);

}  // namespace robotenis::host_sim
