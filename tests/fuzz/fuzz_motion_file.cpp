// The motion file parser (config::parse_motion_text), then the motion built
// and validated from what it returned. Properties:
//   - the parser returns an error with a message naming the file, or 2 to
//     Motion::kMaxWaypoints finite waypoints;
//   - a motion that passes build_valid_motion really does what validation
//     promises: every waypoint in the workspace, the motion within
//     kMaxMotionDuration_s, and at samples independent of the validator's
//     (offset by a third of its spacing) the joints inside their limits and
//     the joint rate within the drive's velocity limit (to the validator's
//     first-order margin).
#include <cmath>
#include <string>
#include <vector>

#include "config/motion_file.hpp"
#include "config/parse.hpp"
#include "fuzz_check.hpp"
#include "kinematics/kinematics.hpp"
#include "trajectory/trajectory.hpp"

namespace {

using robotenis::DeltaKinematics;
using robotenis::Motion;
using robotenis::RobotParams;
using robotenis::Vec3;

void check_valid_motion(const Motion& m, const DeltaKinematics& kin) {
  FUZZ_CHECK(m.duration_s() <= robotenis::kMaxMotionDuration_s, "%g s", m.duration_s());
  const double v_limit = kin.params().drive.velocity_limit_rad_s;
  for (int k = 0; k < m.segment_count(); ++k) {
    const robotenis::Segment& seg = m.segment(k);
    FUZZ_CHECK(kin.check_workspace(seg.start()).ok() && kin.check_workspace(seg.end()).ok(), "segment %d", k + 1);
    constexpr int kProbes = 37;  // not a divisor of the validator's 64
    for (int n = 0; n < kProbes; ++n) {
      const robotenis::CartesianSample s = seg.eval(seg.duration_s() * (n + 1.0 / 3.0) / kProbes);
      const auto j = kin.inverse_motion(s.p_m, s.v_m_s, s.a_m_s2);
      FUZZ_CHECK(j.ok(), "segment %d: a validated sample is unreachable", k + 1);
      FUZZ_CHECK(kin.check_joint_limits(j->alpha_rad).ok(), "segment %d", k + 1);
      for (int i = 0; i < 3; ++i) {
        // The validator bounds |rate| + |accel| h/2 by the limit at its samples;
        // between them the rate may exceed the limit by the curvature term only.
        FUZZ_CHECK(std::fabs(j->alpha_dot_rad_s[i]) <= v_limit * 1.05, "segment %d arm %d: %g rad/s", k + 1, i + 1,
                   j->alpha_dot_rad_s[i]);
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  // The first two bytes choose the limits (0.05 .. 12.8 m/s, 0.5 .. 128 m/s^2),
  // the rest is the file.
  const double v_max = 0.05 * (1 + data[0]);
  const double a_max = 0.5 * (1 + data[1]);
  const std::string text(reinterpret_cast<const char*>(data + 2), size - 2);
  const auto points = robotenis::config::parse_motion_text(text, "fuzz.csv");
  if (!points.ok()) {
    const std::string msg = robotenis::config::describe(points.error());
    FUZZ_CHECK(msg.find("fuzz.csv") != std::string::npos, "the error does not name the file: %s", msg.c_str());
    return 0;
  }
  FUZZ_CHECK(points->size() >= 2 && points->size() <= static_cast<std::size_t>(Motion::kMaxWaypoints), "%zu",
             points->size());
  for (const Vec3& p : *points)
    FUZZ_CHECK(std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()), "%s", "");
  static const RobotParams params{};
  static const DeltaKinematics kin(params);
  static Motion motion;
  const auto valid = robotenis::config::build_valid_motion(*points, v_max, a_max, kin, motion);
  if (!valid.ok()) {
    FUZZ_CHECK(!robotenis::config::describe(valid.error()).empty(), "an error without a message");
    return 0;
  }
  check_valid_motion(motion, kin);
  return 0;
}
