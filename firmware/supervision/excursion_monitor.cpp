#include "supervision/excursion_monitor.hpp"

#include <cmath>
#include <limits>

namespace robotenis {

double ExcursionMonitor::outside_box_m(const Limits& limits, const Vec3& p_m) {
  double e = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    e = std::fmax(e, std::fmax(limits.workspace_min_m[uk] - p_m[k], p_m[k] - limits.workspace_max_m[uk]));
  }
  return e;
}

double ExcursionMonitor::beyond_joint_limits_rad(const Limits& limits, const Vec3& alpha_rad) {
  double e = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < kNumArms; ++i) {
    e = std::fmax(e, std::fmax(limits.joint_min_rad - alpha_rad[i], alpha_rad[i] - limits.joint_max_rad));
  }
  return e;
}

bool ExcursionMonitor::update(const Vec3& alpha_rad) {
  if (!alpha_rad.allFinite()) return false;
  joint_rad_ = std::fmax(joint_rad_, beyond_joint_limits_rad(limits_, alpha_rad));
  const Result<Vec3> p = kin_.forward(alpha_rad);
  if (!p.ok()) return false;
  box_m_ = std::fmax(box_m_, outside_box_m(limits_, *p));
  return true;
}

}  // namespace robotenis
