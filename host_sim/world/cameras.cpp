#include "host_sim/world/cameras.hpp"

#include <cmath>

#include "host_sim/world/ball_world.hpp"
#include "host_sim/world/random.hpp"

namespace robotenis::host_sim {

Result<void> CameraSimParams::validate() const {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    return Error{Status::kInvalidArgument, 0, "cameras.rate_hz must be > 0", rate_hz, 0.0, 0};
  }
  if (!(sigma_px >= 0.0) || !std::isfinite(sigma_px)) {
    return Error{Status::kInvalidArgument, 0, "cameras.sigma_px must be >= 0", sigma_px, 0.0, 0};
  }
  if (!(dropout >= 0.0 && dropout <= 1.0)) {
    return Error{Status::kInvalidArgument, 0, "cameras.dropout must be in [0, 1]", dropout, 1.0, 0};
  }
  if (!(latency_s >= 0.0) || !std::isfinite(latency_s)) {
    return Error{Status::kInvalidArgument, 0, "cameras.latency_s must be >= 0", latency_s, 0.0, 0};
  }
  if (!std::isfinite(t_start_s)) {
    return Error{Status::kInvalidArgument, 0, "cameras.t_start_s is not finite", t_start_s, 0.0, 0};
  }
  return {};
}

Result<CameraSim> CameraSim::make(const game::GameScene& scene, const CameraSimParams& params, std::uint64_t seed) {
  ROBOTENIS_TRY(game::validate(scene));
  ROBOTENIS_TRY(params.validate());
  CameraSim c;
  c.params_ = params;
  for (std::size_t i = 0; i < 2; ++i) {
    Result<game::Camera> cam = game::Camera::make(scene.cameras[i]);
    if (!cam.ok()) return with_context(cam.error(), "camera %zu", i + 1);
    c.cameras_[i] = *cam;
  }
  c.engine_.seed(seed);
  return c;
}

double CameraSim::next_exposure_s() const { return params_.t_start_s + static_cast<double>(frame_) / params_.rate_hz; }

void CameraSim::expose(bool ball_present, const Vec3& ball_T) {
  game::Detection d;
  d.frame = frame_;
  d.t_exposure_s = next_exposure_s();
  for (std::size_t i = 0; i < 2; ++i) {
    // The same draws in every frame and camera, whatever is seen.
    const bool lost = uniform01(engine_) < params_.dropout;
    double nu = 0.0;
    double nv = 0.0;
    gaussian_pair(engine_, nu, nv);
    if (!ball_present || lost) continue;
    const Result<game::Pixel> px = cameras_[i].project(ball_T);
    if (!px.ok()) continue;
    d.seen[i] = true;
    d.px[i] = game::Pixel{px->u + params_.sigma_px * nu, px->v + params_.sigma_px * nv};
  }
  pending_.push_back(d);
  ++frame_;
}

std::size_t CameraSim::poll(double t_now, game::Detection* out, std::size_t max) {
  std::size_t n = 0;
  while (n < max && !pending_.empty() && pending_.front().t_exposure_s + params_.latency_s <= t_now) {
    out[n++] = pending_.front();
    pending_.pop_front();
  }
  return n;
}

Result<int> step_with_cameras(BallWorld& world, CameraSim& cams, double t_end, const Vec3& paddle_centre_T,
                              const Vec3& paddle_velocity_T) {
  const double t0 = world.t();
  int events = 0;
  while (cams.next_exposure_s() <= t_end) {
    const double te = cams.next_exposure_s();
    if (te >= world.t()) {
      const Vec3 c = paddle_centre_T + (world.t() - t0) * paddle_velocity_T;
      ROBOTENIS_ASSIGN_OR_RETURN(const int n, world.step(te, c, paddle_velocity_T));
      events += n;
    }
    cams.expose(world.alive(), world.ball().p);
  }
  ROBOTENIS_ASSIGN_OR_RETURN(
      const int n, world.step(t_end, paddle_centre_T + (world.t() - t0) * paddle_velocity_T, paddle_velocity_T));
  return events + n;
}

}  // namespace robotenis::host_sim
