#include "drivers/canopen/units.hpp"

#include <cmath>

namespace robotenis::canopen {

Status CountConverter::configure(const DriveParams& drive) {
  const double g = drive.gear_ratio;
  const double c = drive.encoder_counts_per_motor_rev;
  if (!std::isfinite(g) || !std::isfinite(c) || g <= 0.0 || c <= 0.0) {
    return Status::kInvalidArgument;
  }
  counts_per_rad_ = c * g / (2.0 * kPi);
  return Status::kOk;
}

double CountConverter::counts_to_rad(std::int64_t counts) const {
  return static_cast<double>(counts) / counts_per_rad_;
}

double CountConverter::counts_s_to_rad_s(std::int32_t counts_s) const {
  return static_cast<double>(counts_s) / counts_per_rad_;
}

Status CountConverter::rad_s_to_counts_s(double rad_s, std::int32_t& out) const {
  if (!std::isfinite(rad_s)) {
    return Status::kInvalidArgument;
  }
  const double c = std::nearbyint(rad_s * counts_per_rad_);
  constexpr double kMax = static_cast<double>(INT32_MAX);
  constexpr double kMin = static_cast<double>(INT32_MIN);
  out = c >= kMax ? INT32_MAX : (c <= kMin ? INT32_MIN : static_cast<std::int32_t>(c));
  return Status::kOk;
}

std::int64_t PositionUnwrapper::update(std::int32_t raw) {
  if (!has_sample_) {
    has_sample_ = true;
    value_ = raw;
  } else {
    // The difference modulo 2^32, read as a signed step.
    constexpr std::int64_t kWrap = std::int64_t{UINT32_MAX} + 1;  // 2^32
    const std::uint32_t diff = static_cast<std::uint32_t>(raw) - static_cast<std::uint32_t>(last_);
    const std::int64_t step = diff <= static_cast<std::uint32_t>(INT32_MAX) ? static_cast<std::int64_t>(diff)
                                                                            : static_cast<std::int64_t>(diff) - kWrap;
    value_ += step;
  }
  last_ = raw;
  return value_;
}

}  // namespace robotenis::canopen
