// Drive units <-> joint units. The drives count motor encoder counts; the
// controller works in joint radians after the gear:
//   joint rad = counts / (counts_per_motor_rev * gear_ratio) * 2 pi.
// The 32-bit position actual (0x6064) wraps; PositionUnwrapper extends it to
// 64 bits by adding the wrapped difference from the last sample, which is
// exact as long as the motor moves less than 2^31 counts between samples.
#pragma once

#include <cstdint>

#include "core/status.hpp"
#include "params/robot_params.hpp"

namespace robotenis::canopen {

class CountConverter {
 public:
  CountConverter() = default;
  /// @retval kOk               usable
  /// @retval kInvalidArgument  gear ratio or counts per revolution not finite and > 0
  Status configure(const DriveParams& drive);

  /// Joint radians of a (64-bit, unwrapped) motor count.
  double counts_to_rad(std::int64_t counts) const;
  /// Joint rad/s of a motor velocity in counts/s.
  double counts_s_to_rad_s(std::int32_t counts_s) const;
  /// Motor counts/s for a joint rad/s, rounded to nearest and saturated to int32.
  /// @retval kInvalidArgument  `rad_s` is not finite (`out` unchanged)
  Status rad_s_to_counts_s(double rad_s, std::int32_t& out) const;
  /// Motor counts per joint radian.
  double counts_per_rad() const { return counts_per_rad_; }

 private:
  double counts_per_rad_ = 1.0;  // until configure() gives the drive's
};

class PositionUnwrapper {
 public:
  /// The first sample is taken as it is (sign-extended); each next one adds
  /// the wrapped difference to the previous sample.
  std::int64_t update(std::int32_t raw);
  bool has_sample() const { return has_sample_; }
  std::int64_t value() const { return value_; }
  void reset() {
    has_sample_ = false;
    value_ = 0;
    last_ = 0;
  }

 private:
  bool has_sample_ = false;
  std::int32_t last_ = 0;
  std::int64_t value_ = 0;
};

}  // namespace robotenis::canopen
