#include "cli_common.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "motion_file.hpp"
#include "robot_file.hpp"

namespace robotenis::tools {

double parse_number(const std::string& text, const std::string& what) {
  // Decimal notation only: strtod would also take hex ("0x1"), "inf", leading blanks.
  for (char c : text) {
    if (!((c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' || c == '+' || c == '-')) {
      throw CliError(what + ": '" + text + "' is not a finite number");
    }
  }
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
    throw CliError(what + ": '" + text + "' is not a finite number");
  }
  return v;
}

double parse_positive(const std::string& text, const std::string& what) {
  const double v = parse_number(text, what);
  if (!(v > 0.0)) throw CliError(what + ": must be greater than 0, got " + text);
  return v;
}

Vec3 parse_point(const std::string& text, const std::string& what) {
  Vec3 p;
  std::size_t start = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = text.find(',', start);
    if ((k < 2) != (comma != std::string::npos)) {
      throw CliError(what + ": expected X,Y,Z (three numbers in metres), got '" + text + "'");
    }
    const std::string field = text.substr(start, k < 2 ? comma - start : std::string::npos);
    p[k] = parse_number(field, what + " " + "xyz"[k]);
    start = comma + 1;
  }
  return p;
}

void check_output_file(const std::string& path, const std::string& option) {
  if (path.empty()) return;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT, 0644);  // no O_TRUNC: an existing file keeps its data
  if (fd < 0) throw CliError(option + ": cannot write '" + path + "': " + std::strerror(errno));
  ::close(fd);
}

double parse_in_range(const std::string& text, const std::string& what, double lo, double hi) {
  const double v = parse_number(text, what);
  if (v < lo || v > hi) {
    char range[96];
    std::snprintf(range, sizeof range, " must be in [%g, %g], got ", lo, hi);
    throw CliError(what + ":" + range + text);
  }
  return v;
}

RobotParams load_robot(const std::string& path) {
  RobotParams p;
  if (path.empty()) return p;
  std::string error;
  if (!load_robot_file(path, p, error)) throw CliError(error);
  return p;
}

DynamicsModel parse_model(const std::string& text) {
  DynamicsModel m = DynamicsModel::kFull;
  if (parse_dynamics_model(text.c_str(), m) != Status::kOk) {
    throw CliError("--model: '" + text + "' is not one of full, lumped, massless");
  }
  return m;
}

std::string describe(const Error& e, const char* index_name) {
  char buf[320];
  return format_error(e, index_name, buf, sizeof buf);
}

void build_valid_motion(const std::vector<Vec3>& waypoints, double v_max, double a_max,
                        const DeltaKinematics& kin, Motion& motion) {
  const Error b = motion.build(waypoints.data(), static_cast<int>(waypoints.size()), v_max, a_max);
  if (b.code != Status::kOk) throw CliError("motion rejected: " + describe(b));
  const Error v = validate_motion(motion, kin);
  if (v.code != Status::kOk) throw CliError("motion rejected: " + describe(v));
}

std::vector<Vec3> waypoints_from_options(const std::string& motion_file, const std::string& from,
                                         const std::string& to) {
  const bool have_file = !motion_file.empty();
  const bool have_points = !from.empty() || !to.empty();
  if (have_file && have_points) throw CliError("give either --motion FILE or --from/--to, not both");
  if (have_file) {
    std::vector<Vec3> w;
    std::string error;
    if (!load_motion_file(motion_file, w, error)) throw CliError(error);
    return w;
  }
  if (from.empty() || to.empty()) throw CliError("a motion needs --motion FILE, or both --from X,Y,Z and --to X,Y,Z");
  return {parse_point(from, "--from"), parse_point(to, "--to")};
}

}  // namespace robotenis::tools
