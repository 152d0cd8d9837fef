#include "config/motion_file.hpp"

#include <sstream>

#include "config/parse.hpp"

namespace robotenis::config {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

/// "motion file '<name>'<where><what>", the name shortened if the line would not fit.
struct Where {
  const std::string& name;
  std::string at;  // " line 3: " or ": "
};

Error malformed(const Where& where, const std::string& what) {
  return file_error(Status::kMalformed, "motion file", where.name, where.at + what);
}

bool is_header(const std::string& line) {
  std::string compact;
  for (char c : line) {
    if (c != ' ' && c != '\t') compact += c;
  }
  return compact == "x,y,z";
}

/// One waypoint line "x,y,z"; `where` prefixes the messages.
Result<Vec3> parse_waypoint(const std::string& line, const Where& where) {
  if (line.back() == ',') return malformed(where, "expected 3 values x,y,z, found a trailing comma");
  Vec3 p;
  std::istringstream fields(line);
  std::string field;
  int k = 0;
  while (std::getline(fields, field, ',')) {
    if (k >= 3) return malformed(where, "expected 3 values x,y,z, found more");
    const std::string f = trim(field);
    const Result<double> v = parse_number(f, "");
    if (!v.ok()) return malformed(where, "'" + f + "' is not a number (" + "xyz"[k] + ")");
    p[k++] = *v;
  }
  if (k != 3) return malformed(where, "expected 3 values x,y,z, found " + std::to_string(k));
  return p;
}

}  // namespace

Result<std::vector<Vec3>> parse_motion_text(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  std::vector<Vec3> points;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const Where where{name, " line " + std::to_string(line_no) + ": "};
    if (!header_seen) {
      if (!is_header(t)) return malformed(where, "expected the header 'x,y,z', found '" + t + "'");
      header_seen = true;
      continue;
    }
    ROBOTENIS_ASSIGN_OR_RETURN(const Vec3 p, parse_waypoint(t, where));
    if (points.size() >= static_cast<std::size_t>(Motion::kMaxWaypoints)) {
      return file_error(Status::kCapacityExceeded, "motion file", name,
                        where.at + "more than " + std::to_string(Motion::kMaxWaypoints) + " waypoints (the limit)");
    }
    points.push_back(p);
  }
  const Where file{name, ": "};
  if (!header_seen) return malformed(file, "no header 'x,y,z' and no waypoints");
  if (points.size() < 2) {
    return malformed(file, "a motion needs at least 2 waypoints, found " + std::to_string(points.size()));
  }
  return points;
}

Result<std::vector<Vec3>> load_motion_file(const std::string& path) {
  ROBOTENIS_ASSIGN_OR_RETURN(const std::string text, read_regular_file(path, "motion file", kMaxMotionFileBytes));
  return parse_motion_text(text, path);
}

Result<std::vector<Vec3>> load_waypoints(const std::string& path) {
  if (path.empty()) return parse_motion_text(builtin_tabletennis_motion_text(), "built-in table-tennis motion");
  return load_motion_file(path);
}

Result<void> build_valid_motion(const std::vector<Vec3>& waypoints, double v_max, double a_max,
                                const DeltaKinematics& kin, Motion& motion) {
  const Result<void> built = motion.build(waypoints.data(), static_cast<int>(waypoints.size()), v_max, a_max);
  if (!built.ok()) return with_context(built.error(), "motion rejected");
  const Result<void> valid = validate_motion(motion, kin);
  if (!valid.ok()) return with_context(valid.error(), "motion rejected");
  return {};
}

}  // namespace robotenis::config
