// The table-tennis scene as the firmware sees it (SPEC section 10): the ball's
// physical constants, the table and the net, the paddle on the platform, the
// table frame T against the robot's base frame B, the two cameras and the aim
// point. Every number here is a default a user can change (the scene file,
// config/scene_file.hpp; `robotenis play` options). What only the simulated
// world knows (the launcher, the camera noise it adds, the dropouts) lives in
// host_sim/world/.
//
// Frames: T has its origin at the centre of the table surface, X towards the
// opponent, Y to the robot's left, Z up; B is the robot's base frame (z down):
// x_B = X, y_B = -Y, z_B = -Z, its origin at base_origin_T.
#pragma once

#include <array>
#include <cmath>

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"

namespace robotenis::game {

// The defaults below are SPEC section 10's scene.
// NOLINTBEGIN(readability-magic-numbers)

struct BallParams {
  double mass_kg = 0.0027;
  double radius_m = 0.020;
  double inertia_factor = 2.0 / 3.0;  // I = factor * m r^2 (a thin shell)
  double air_density_kg_m3 = 1.2;
  double drag_coefficient = 0.47;  // F_D = -1/2 rho C_D A |v| v, A = pi r^2
  double lift_coefficient = 1.0;   // F_M = 1/2 rho C_L A r (w x v)
  double gravity_mps2 = 9.81;      // along -Z
};

/// A contact: normal restitution (of the velocity relative to the surface) and Coulomb friction.
struct ContactParams {
  double restitution = 0.9;
  double friction = 0.25;
};

struct TableParams {
  double length_m = 2.74;  // X in [-length/2, length/2]
  double width_m = 1.525;  // Y in [-width/2, width/2]; the surface at Z = 0
  double net_height_m = 0.1525;
  double net_overhang_m = 0.1525;  // the net's extent past each side line
  ContactParams contact{0.90, 0.25};
};

struct PaddleParams {
  /// Centre of the paddle's face from the platform centre, in B. [m]
  Vec3 offset_B{0.08, 0.0, 0.05};
  /// Face normal in B (unit; towards the opponent, tilted 15 degrees up).
  Vec3 normal_B{0.9659258262890683, 0.0, -0.25881904510252074};
  double radius_m = 0.075;
  ContactParams contact{0.85, 0.4};
};

struct FrameParams {
  Vec3 base_origin_T{-1.45, 0.0, 1.05};  // B's origin in T
  Vec3 point_to_table(const Vec3& p_B) const { return base_origin_T + vector_to_table(p_B); }
  Vec3 point_to_base(const Vec3& p_T) const { return vector_to_base(p_T - base_origin_T); }
  static Vec3 vector_to_table(const Vec3& v_B) { return {v_B.x(), -v_B.y(), -v_B.z()}; }
  static Vec3 vector_to_base(const Vec3& v_T) { return {v_T.x(), -v_T.y(), -v_T.z()}; }
};

/// A pinhole camera: its centre, the point it looks at (the image's "up" is
/// the table's +Z), its focal length and image size; the principal point at
/// the image centre.
struct CameraParams {
  Vec3 centre_T{-2.2, 1.0, 1.6};
  Vec3 look_at_T{0.0, 0.0, 0.2};
  double focal_px = 1200.0;
  double width_px = 1280.0;
  double height_px = 1024.0;
};

struct GameScene {
  BallParams ball{};
  TableParams table{};
  PaddleParams paddle{};
  FrameParams frames{};
  std::array<CameraParams, 2> cameras{CameraParams{{-2.2, 1.0, 1.6}}, CameraParams{{-2.2, -1.0, 1.6}}};
  double camera_rate_hz = 200.0;
  double camera_sigma_px = 0.5;  // the detections' noise, as the estimator assumes it
  /// Where returns are aimed: by default the centre of the opponent's half, on the table.
  Vec3 aim_T{0.685, 0.0, 0.0};
};

// NOLINTEND(readability-magic-numbers)

/// Every field in its domain: masses, lengths, the focal length and image sizes > 0; restitutions in [0, 1];
/// frictions >= 0; the paddle's normal of unit length (within 1e-6); everything finite.
/// @retval kInvalidArgument  the first field out of its domain (the message names it)
Result<void> validate(const GameScene& scene);

}  // namespace robotenis::game
