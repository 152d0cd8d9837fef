#include "game/scene.hpp"

#include <cmath>

namespace robotenis::game {

namespace {

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

Result<void> positive(double v, const char* name) {
  if (std::isfinite(v) && v > 0.0) return {};
  return make_error(Status::kInvalidArgument, "scene: %s must be > 0 (got %g)", name, v);
}

Result<void> contact(const ContactParams& c, const char* restitution, const char* friction) {
  if (!(std::isfinite(c.restitution) && c.restitution >= 0.0 && c.restitution <= 1.0)) {
    return make_error(Status::kInvalidArgument, "scene: %s must be in [0, 1] (got %g)", restitution, c.restitution);
  }
  if (!(std::isfinite(c.friction) && c.friction >= 0.0)) {
    return make_error(Status::kInvalidArgument, "scene: %s must be >= 0 (got %g)", friction, c.friction);
  }
  return {};
}

}  // namespace

Result<void> validate(const GameScene& s) {
  ROBOTENIS_TRY(positive(s.ball.mass_kg, "ball.mass_kg"));
  ROBOTENIS_TRY(positive(s.ball.radius_m, "ball.radius_m"));
  ROBOTENIS_TRY(positive(s.ball.inertia_factor, "ball.inertia_factor"));
  ROBOTENIS_TRY(positive(s.ball.air_density_kg_m3, "ball.air_density_kg_m3"));
  if (!(std::isfinite(s.ball.drag_coefficient) && s.ball.drag_coefficient >= 0.0)) {
    return make_error(Status::kInvalidArgument, "scene: ball.drag_coefficient must be >= 0");
  }
  if (!std::isfinite(s.ball.lift_coefficient)) {
    return make_error(Status::kInvalidArgument, "scene: ball.lift_coefficient is not a number");
  }
  if (!(std::isfinite(s.ball.gravity_mps2) && s.ball.gravity_mps2 >= 0.0)) {
    return make_error(Status::kInvalidArgument, "scene: ball.gravity_mps2 must be >= 0");
  }
  ROBOTENIS_TRY(positive(s.table.length_m, "table.length_m"));
  ROBOTENIS_TRY(positive(s.table.width_m, "table.width_m"));
  ROBOTENIS_TRY(positive(s.table.net_height_m, "table.net_height_m"));
  if (!(std::isfinite(s.table.net_overhang_m) && s.table.net_overhang_m >= 0.0)) {
    return make_error(Status::kInvalidArgument, "scene: table.net_overhang_m must be >= 0");
  }
  ROBOTENIS_TRY(contact(s.table.contact, "table.restitution", "table.friction"));
  ROBOTENIS_TRY(positive(s.paddle.radius_m, "paddle.radius_m"));
  ROBOTENIS_TRY(contact(s.paddle.contact, "paddle.restitution", "paddle.friction"));
  if (!finite(s.paddle.offset_B)) return make_error(Status::kInvalidArgument, "scene: paddle.offset_m is not finite");
  if (!finite(s.paddle.normal_B) || std::fabs(s.paddle.normal_B.norm() - 1.0) > 1e-6) {
    return make_error(Status::kInvalidArgument, "scene: paddle.normal must be a unit vector (length %g)",
                      s.paddle.normal_B.norm());
  }
  if (!finite(s.frames.base_origin_T)) {
    return make_error(Status::kInvalidArgument, "scene: frames.base_origin_m is not finite");
  }
  for (const CameraParams& c : s.cameras) {
    if (!finite(c.centre_T) || !finite(c.look_at_T)) {
      return make_error(Status::kInvalidArgument, "scene: a camera's centre or look-at point is not finite");
    }
    ROBOTENIS_TRY(positive(c.focal_px, "camera focal_px"));
    ROBOTENIS_TRY(positive(c.width_px, "camera width_px"));
    ROBOTENIS_TRY(positive(c.height_px, "camera height_px"));
  }
  ROBOTENIS_TRY(positive(s.camera_rate_hz, "cameras.rate_hz"));
  if (!(std::isfinite(s.camera_sigma_px) && s.camera_sigma_px >= 0.0)) {
    return make_error(Status::kInvalidArgument, "scene: cameras.noise_px must be >= 0");
  }
  if (!finite(s.aim_T)) return make_error(Status::kInvalidArgument, "scene: aim.point_m is not finite");
  return {};
}

}  // namespace robotenis::game
