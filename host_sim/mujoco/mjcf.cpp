#include "host_sim/mujoco/mjcf.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>

#include <Eigen/Geometry>

namespace robotenis::mujoco {
namespace {

using Vec3 = Eigen::Vector3d;

std::size_t idx(int i) { return static_cast<std::size_t>(i); }

// The forearm's inertia about its own axis, as a share of the inertia across
// it: a thin rod has none; MuJoCo wants a positive one. Its spin is held at
// zero rate in the comparison, so the value does not enter the torques.
constexpr double kAxialInertiaShare = 1e-6;
// The same for the arm about its own length (it only turns about the motor axis).
constexpr double kArmLengthwiseShare = 1e-6;
// Radius of the drawn capsules [m] (no mass: inertiafromgeom is off).
constexpr double kDrawRadius = 0.01;

void append(std::string& out, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
void append(std::string& out, const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (n > 0) out.append(buf, static_cast<std::size_t>(std::min<int>(n, static_cast<int>(sizeof buf) - 1)));
}

Vec3 radial(const RobotParams& p, int arm) {
  const double th = p.geometry.arm_azimuth_rad[idx(arm)];
  return {std::cos(th), std::sin(th), 0.0};
}

}  // namespace

Eigen::Vector4d quat_z_to(const Vec3& u) {
  const Vec3 z(0.0, 0.0, 1.0);
  const Vec3 axis = z.cross(u);
  const double s = axis.norm();
  const double c = z.dot(u);
  if (s < 1e-15) return {1.0, 0.0, 0.0, 0.0};
  const double angle = std::atan2(s, c);
  const Vec3 a = axis / s * std::sin(0.5 * angle);
  return {std::cos(0.5 * angle), a.x(), a.y(), a.z()};
}

std::string arm_body_name(int arm) { return "arm" + std::to_string(arm + 1); }
std::string forearm_body_name(int arm) { return "forearm" + std::to_string(arm + 1); }
std::string hinge_name(int arm) { return "alpha" + std::to_string(arm + 1); }
std::string ball_name(int arm) { return "elbow" + std::to_string(arm + 1); }
std::string forearm_end_site(int arm) { return "forearm_end" + std::to_string(arm + 1); }
std::string platform_site(int arm) { return "platform_joint" + std::to_string(arm + 1); }

Result<double> home_height(const RobotParams& p) {
  const Geometry& g = p.geometry;
  const double reach = g.base_radius_m + g.arm_length_m - g.platform_radius_m;
  const double h2 = g.forearm_length_m * g.forearm_length_m - reach * reach;
  if (!(h2 > 0.0)) {
    return make_error(Status::kUnreachable, "the forearms cannot close the loops with the arms horizontal");
  }
  return std::sqrt(h2);
}

double arm_central_inertia(const RobotParams& p) {
  const double half = 0.5 * p.geometry.arm_length_m;
  return p.inertia.arm_motor_inertia_kgm2 - p.inertia.arm_mass_kg * half * half;
}

Result<std::string> generate_mjcf(const RobotParams& p) {
  const Geometry& g = p.geometry;
  const Inertia& in = p.inertia;
  ROBOTENIS_ASSIGN_OR_RETURN(const double z_home, home_height(p));
  const double ic = arm_central_inertia(p);
  if (!(ic > 0.0)) {
    return make_error(Status::kInvalidArgument,
                      "I_t = %g kg m^2 is below m_a (L_a/2)^2 = %g kg m^2: no rigid arm has that inertia",
                      in.arm_motor_inertia_kgm2, in.arm_motor_inertia_kgm2 - ic);
  }
  const double lb = g.forearm_length_m;
  const double rod_across = in.forearm_mass_kg * lb * lb / 12.0;
  std::string x;
  x.reserve(8192);
  append(x, "<mujoco model=\"robotenis\">\n");
  append(x, "  <!-- generated from the robot file by host_sim/mujoco/mjcf.cpp; base frame: z down -->\n");
  append(x, "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n");
  append(x, "  <option gravity=\"0 0 %.17g\" timestep=\"%.17g\" integrator=\"Euler\"/>\n", in.gravity_mps2,
         p.control_period_s);
  append(x, "  <worldbody>\n");
  for (int i = 0; i < kNumArms; ++i) {
    const Vec3 w = radial(p, i);
    const Vec3 motor = g.base_radius_m * w;
    const Vec3 axis(w.y(), -w.x(), 0.0);  // r x z: alpha > 0 turns the elbow down (+z)
    // Inertia about the arm's centre, in the (world-aligned) arm frame: ic about every axis
    // across the arm, almost nothing along it.
    const double il = kArmLengthwiseShare * ic;
    const Eigen::Matrix3d ia = ic * Eigen::Matrix3d::Identity() + (il - ic) * w * w.transpose();
    const Vec3 com = 0.5 * g.arm_length_m * w;
    const Vec3 elbow = g.arm_length_m * w;
    // The forearm at home: from B = (R + L_a) w to C = r w + z_home z.
    const Vec3 rod = ((g.platform_radius_m - g.base_radius_m - g.arm_length_m) * w + Vec3(0.0, 0.0, z_home)) / lb;
    const Eigen::Vector4d q = quat_z_to(rod);
    append(x, "    <body name=\"%s\" pos=\"%.17g %.17g 0\">\n", arm_body_name(i).c_str(), motor.x(), motor.y());
    append(x, "      <joint name=\"%s\" type=\"hinge\" axis=\"%.17g %.17g 0\"/>\n", hinge_name(i).c_str(), axis.x(),
           axis.y());
    append(x,
           "      <inertial pos=\"%.17g %.17g 0\" mass=\"%.17g\" fullinertia=\"%.17g %.17g %.17g %.17g %.17g "
           "%.17g\"/>\n",
           com.x(), com.y(), in.arm_mass_kg, ia(0, 0), ia(1, 1), ia(2, 2), ia(0, 1), ia(0, 2), ia(1, 2));
    append(x,
           "      <geom type=\"capsule\" fromto=\"0 0 0 %.17g %.17g 0\" size=\"%g\" contype=\"0\" "
           "conaffinity=\"0\"/>\n",
           elbow.x(), elbow.y(), kDrawRadius);
    append(x, "      <body name=\"%s\" pos=\"%.17g %.17g 0\" quat=\"%.17g %.17g %.17g %.17g\">\n",
           forearm_body_name(i).c_str(), elbow.x(), elbow.y(), q[0], q[1], q[2], q[3]);
    append(x, "        <joint name=\"%s\" type=\"ball\"/>\n", ball_name(i).c_str());
    append(x, "        <inertial pos=\"0 0 %.17g\" mass=\"%.17g\" diaginertia=\"%.17g %.17g %.17g\"/>\n", 0.5 * lb,
           in.forearm_mass_kg, rod_across, rod_across, kAxialInertiaShare * rod_across);
    append(x,
           "        <geom type=\"capsule\" fromto=\"0 0 0 0 0 %.17g\" size=\"%g\" contype=\"0\" conaffinity=\"0\"/>\n",
           lb, kDrawRadius);
    append(x, "        <site name=\"%s\" pos=\"0 0 %.17g\"/>\n", forearm_end_site(i).c_str(), lb);
    append(x, "      </body>\n    </body>\n");
  }
  const double r = g.platform_radius_m;
  append(x, "    <body name=\"%s\" pos=\"0 0 %.17g\">\n", kPlatformBody, z_home);
  const char* axes[3] = {"1 0 0", "0 1 0", "0 0 1"};
  const double refs[3] = {0.0, 0.0, z_home};
  for (int k = 0; k < 3; ++k) {
    append(x, "      <joint name=\"%s\" type=\"slide\" axis=\"%s\" ref=\"%.17g\"/>\n", kSlideNames[k], axes[k],
           refs[k]);
  }
  append(x, "      <inertial pos=\"0 0 0\" mass=\"%.17g\" diaginertia=\"%.17g %.17g %.17g\"/>\n", in.platform_mass_kg,
         0.25 * in.platform_mass_kg * r * r, 0.25 * in.platform_mass_kg * r * r, 0.5 * in.platform_mass_kg * r * r);
  append(x, "      <geom type=\"cylinder\" size=\"%.17g 0.005\" contype=\"0\" conaffinity=\"0\"/>\n", r);
  for (int i = 0; i < kNumArms; ++i) {
    const Vec3 c = r * radial(p, i);
    append(x, "      <site name=\"%s\" pos=\"%.17g %.17g 0\"/>\n", platform_site(i).c_str(), c.x(), c.y());
  }
  append(x, "    </body>\n  </worldbody>\n  <equality>\n");
  for (int i = 0; i < kNumArms; ++i) {
    // The anchor is in the forearm's frame; MuJoCo finds the platform's point at qpos0 (home).
    append(x, "    <connect name=\"loop%d\" body1=\"%s\" body2=\"%s\" anchor=\"0 0 %.17g\"/>\n", i + 1,
           forearm_body_name(i).c_str(), kPlatformBody, lb);
  }
  append(x, "  </equality>\n</mujoco>\n");
  return x;
}

}  // namespace robotenis::mujoco
