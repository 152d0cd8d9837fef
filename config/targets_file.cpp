#include "config/targets_file.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "config/parse.hpp"

namespace robotenis::config {
namespace {

constexpr int kFields = 8;
constexpr const char* kFieldNames[kFields] = {"t_send", "x", "y", "z", "t_arrive", "vx", "vy", "vz"};
constexpr const char* kHeader = "t_send,x,y,z,t_arrive,vx,vy,vz";
constexpr const char* kKind = "targets file";

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::string compact(const std::string& line) {
  std::string c;
  for (char ch : line) {
    if (ch != ' ' && ch != '\t') c += ch;
  }
  return c;
}

Error malformed(const std::string& name, int line, const std::string& what) {
  return file_error(Status::kMalformed, kKind, name, " line " + std::to_string(line) + ": " + what);
}

Result<TargetLine> parse_line(const std::string& text, const std::string& name, int line) {
  if (text.back() == ',')
    return malformed(name, line, "expected 8 values " + std::string(kHeader) + ", found a trailing comma");
  double v[kFields] = {};
  std::istringstream fields(text);
  std::string field;
  int k = 0;
  while (std::getline(fields, field, ',')) {
    if (k >= kFields) return malformed(name, line, "expected 8 values " + std::string(kHeader) + ", found more");
    const std::string f = trim(field);
    const Result<double> x = parse_number(f, "");
    if (!x.ok()) return malformed(name, line, "'" + f + "' is not a number (" + kFieldNames[k] + ")");
    v[k++] = *x;
  }
  if (k != kFields) {
    return malformed(name, line, "expected 8 values " + std::string(kHeader) + ", found " + std::to_string(k));
  }
  for (int i : {0, 4}) {
    if (v[i] < 0.0 || v[i] > kMaxTargetTime_s) {
      char got[32];
      (void)std::snprintf(got, sizeof got, "%g", v[i]);
      return malformed(name, line,
                       std::string(kFieldNames[i]) + " must be in [0, 600] s on the motion clock, got " + got);
    }
  }
  TargetLine t;
  t.t_send_s = v[0];
  t.request.p_m = Vec3(v[1], v[2], v[3]);
  t.request.t_arrive_s = v[4];
  t.request.v_m_s = Vec3(v[5], v[6], v[7]);
  t.line = line;
  return t;
}

}  // namespace

Result<std::vector<TargetLine>> parse_targets_text(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  std::vector<TargetLine> targets;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (!header_seen) {
      if (compact(t) != kHeader) {
        return malformed(name, line_no, "expected the header '" + std::string(kHeader) + "', found '" + t + "'");
      }
      header_seen = true;
      continue;
    }
    ROBOTENIS_ASSIGN_OR_RETURN(TargetLine target, parse_line(t, name, line_no));
    if (targets.size() >= kMaxTargets) {
      return file_error(
          Status::kCapacityExceeded, kKind, name,
          " line " + std::to_string(line_no) + ": more than " + std::to_string(kMaxTargets) + " targets (the limit)");
    }
    if (!targets.empty() && target.t_send_s < targets.back().t_send_s) {
      return malformed(name, line_no, "t_send goes back in time (before the line above's)");
    }
    target.request.id = static_cast<std::uint32_t>(targets.size() + 1);
    targets.push_back(target);
  }
  if (!header_seen) {
    return file_error(Status::kMalformed, kKind, name, ": no header '" + std::string(kHeader) + "' and no targets");
  }
  if (targets.empty()) return file_error(Status::kMalformed, kKind, name, ": no targets after the header");
  return targets;
}

Result<std::vector<TargetLine>> load_targets_file(const std::string& path) {
  ROBOTENIS_ASSIGN_OR_RETURN(const std::string text, read_regular_file(path, kKind, kMaxTargetsFileBytes));
  return parse_targets_text(text, path);
}

}  // namespace robotenis::config
