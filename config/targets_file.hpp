// Target streams: the file `robotenis sim --targets` replays. '#' comment lines,
// the header "t_send,x,y,z,t_arrive,vx,vy,vz", then one target a line: sent at
// t_send, to be at (x, y, z) [m] at t_arrive with velocity (vx, vy, vz) [m/s],
// both times in seconds on the motion clock (0: the robot, holding at the ready
// point, starts taking targets). t_send never decreases from one line to the
// next. Whether a target can be flown is the planner's to say, at run time
// (a target arriving before it is sent is rejected then, not here).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "planning/target.hpp"

namespace robotenis::config {

/// The largest targets file read [bytes] ...
inline constexpr std::size_t kMaxTargetsFileBytes = 1U << 20U;
/// ... the most targets in it ...
inline constexpr std::size_t kMaxTargets = 10000;
/// ... and the latest time a target may be sent or due [s] (the run's length is bounded by it).
inline constexpr double kMaxTargetTime_s = 600.0;

struct TargetLine {
  double t_send_s = 0.0;
  TargetRequest request{};  // request.id: the target's number in the file (1-based)
  int line = 0;             // its line in the file
};

/// The targets of the file at `path`, a regular file of at most
/// kMaxTargetsFileBytes with at most kMaxTargets targets; the error names the
/// file and the line and says what is wrong.
Result<std::vector<TargetLine>> load_targets_file(const std::string& path);
/// The same from text already in memory; `name` is used in messages.
Result<std::vector<TargetLine>> parse_targets_text(const std::string& text, const std::string& name);

}  // namespace robotenis::config
