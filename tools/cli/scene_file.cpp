#include "tools/cli/scene_file.hpp"

#include <array>
#include <cmath>

#include "config/parse.hpp"
#include "config/toml_schema.hpp"

using robotenis::config::apply_schema;
using robotenis::config::file_error;
using robotenis::config::in_file;
using robotenis::config::number;
using robotenis::config::numbers;
using robotenis::config::parse_toml_text;
using robotenis::config::read_regular_file;
using robotenis::config::Schema;
using robotenis::config::Setter;

namespace robotenis::tools {
namespace {

constexpr const char* kKind = "scene file";
constexpr double kMs = 1e-3;

Setter vec3(Vec3& target) {
  return [&target](const toml::node& n, std::string& why) {
    std::array<double, 3> v{};
    if (!numbers(v)(n, why)) return false;
    target = Vec3(v[0], v[1], v[2]);
    return true;
  };
}

/// [min, max] with min <= max (equal: the value is fixed).
Setter span(double& lo, double& hi) {
  return [&lo, &hi](const toml::node& n, std::string& why) {
    std::array<double, 2> v{};
    if (!numbers(v)(n, why)) return false;
    if (!(v[0] <= v[1])) {
      why = "expected [min, max] with min <= max";
      return false;
    }
    lo = v[0];
    hi = v[1];
    return true;
  };
}

Schema make_schema(SceneSetup& s, std::array<double, 2>& launcher_y, double& latency_ms) {
  game::GameScene& g = s.scene;
  host_sim::ServeParams& sv = s.serve;
  auto camera = [](game::CameraParams& c) -> std::map<std::string, Setter> {
    return {{"centre_m", vec3(c.centre_T)},
            {"look_at_m", vec3(c.look_at_T)},
            {"focal_px", number(c.focal_px)},
            {"width_px", number(c.width_px)},
            {"height_px", number(c.height_px)}};
  };
  return {
      {"ball",
       {{"mass_kg", number(g.ball.mass_kg)},
        {"radius_m", number(g.ball.radius_m)},
        {"inertia_factor", number(g.ball.inertia_factor)},
        {"air_density_kg_m3", number(g.ball.air_density_kg_m3)},
        {"drag_coefficient", number(g.ball.drag_coefficient)},
        {"lift_coefficient", number(g.ball.lift_coefficient)},
        {"gravity_mps2", number(g.ball.gravity_mps2)}}},
      {"table",
       {{"length_m", number(g.table.length_m)},
        {"width_m", number(g.table.width_m)},
        {"net_height_m", number(g.table.net_height_m)},
        {"net_overhang_m", number(g.table.net_overhang_m)},
        {"restitution", number(g.table.contact.restitution)},
        {"friction", number(g.table.contact.friction)}}},
      {"paddle",
       {{"offset_m", vec3(g.paddle.offset_B)},
        {"normal", vec3(g.paddle.normal_B)},
        {"radius_m", number(g.paddle.radius_m)},
        {"restitution", number(g.paddle.contact.restitution)},
        {"friction", number(g.paddle.contact.friction)}}},
      {"frames", {{"base_origin_m", vec3(g.frames.base_origin_T)}}},
      {"camera1", camera(g.cameras[0])},
      {"camera2", camera(g.cameras[1])},
      {"cameras",
       {{"rate_hz", number(g.camera_rate_hz)},
        {"noise_px", number(g.camera_sigma_px)},
        {"dropout", number(s.cameras.dropout)},
        {"latency_ms", number(latency_ms)}}},
      {"serve",
       {{"launcher_x_m", number(sv.launcher_x_m)},
        {"launcher_y_m", numbers(launcher_y)},
        {"launcher_z_m", number(sv.launcher_z_m)},
        {"bounce_x_m", span(sv.bounce_x_min_m, sv.bounce_x_max_m)},
        {"bounce_y_m", span(sv.bounce_y_min_m, sv.bounce_y_max_m)},
        {"flight_time_s", span(sv.flight_time_min_s, sv.flight_time_max_s)},
        {"spin_y_rev_s", span(sv.spin_y_min_rev_s, sv.spin_y_max_rev_s)},
        {"spin_z_rev_s", span(sv.spin_z_min_rev_s, sv.spin_z_max_rev_s)}}},
      {"aim", {{"point_m", vec3(g.aim_T)}}},
  };
}

}  // namespace

Result<SceneSetup> parse_scene_text(const std::string& text, const std::string& name) {
  ROBOTENIS_ASSIGN_OR_RETURN(const toml::table root, parse_toml_text(text, kKind, name, kMaxSceneFileBytes));
  SceneSetup s;
  std::array<double, 2> launcher_y{s.serve.launcher_y_min_m, s.serve.launcher_y_max_m};
  double latency_ms = s.cameras.latency_s / kMs;
  const Result<void> applied = apply_schema(root, make_schema(s, launcher_y, latency_ms));
  if (!applied.ok()) return in_file(applied.error(), kKind, name);
  if (!(launcher_y[0] <= launcher_y[1])) {
    return file_error(Status::kInvalidArgument, kKind, name,
                      ": serve.launcher_y_m: expected [min, max] with min <= max");
  }
  s.serve.launcher_y_min_m = launcher_y[0];
  s.serve.launcher_y_max_m = launcher_y[1];
  s.cameras.latency_s = latency_ms * kMs;
  s.cameras.rate_hz = s.scene.camera_rate_hz;
  s.cameras.sigma_px = s.scene.camera_sigma_px;
  const double n = s.scene.paddle.normal_B.norm();
  if (std::isfinite(n) && n > 0.0) s.scene.paddle.normal_B /= n;  // a direction: any length will do
  for (const Result<void>& r : {game::validate(s.scene), s.serve.validate(), s.cameras.validate()}) {
    if (!r.ok()) return in_file(r.error(), kKind, name);
  }
  return s;
}

Result<SceneSetup> load_scene_file(const std::string& path) {
  ROBOTENIS_ASSIGN_OR_RETURN(const std::string text, read_regular_file(path, kKind, kMaxSceneFileBytes));
  return parse_scene_text(text, path);
}

Result<SceneSetup> load_scene(const std::string& path) {
  if (path.empty()) {
    SceneSetup s;
    s.cameras = host_sim::CameraSimParams::from_scene(s.scene);
    return s;
  }
  return load_scene_file(path);
}

}  // namespace robotenis::tools
