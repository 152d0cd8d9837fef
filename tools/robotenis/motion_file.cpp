#include "motion_file.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace robotenis::tools {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace

bool parse_motion_text(const std::string& text, const std::string& name, std::vector<Vec3>& out,
                       std::string& error) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  std::vector<Vec3> points;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string where = "motion file '" + name + "' line " + std::to_string(line_no) + ": ";
    if (!header_seen) {
      std::string compact;
      for (char c : t) {
        if (c != ' ' && c != '\t') compact += c;
      }
      if (compact != "x,y,z") {
        error = where + "expected the header 'x,y,z', found '" + t + "'";
        return false;
      }
      header_seen = true;
      continue;
    }
    if (t.back() == ',') {
      error = where + "expected 3 values x,y,z, found a trailing comma";
      return false;
    }
    Vec3 p;
    std::istringstream fields(t);
    std::string field;
    int k = 0;
    while (std::getline(fields, field, ',')) {
      const std::string f = trim(field);
      if (k >= 3) {
        error = where + "expected 3 values x,y,z, found more";
        return false;
      }
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(f.c_str(), &end);
      const bool decimal = f.find_first_not_of("0123456789.eE+-") == std::string::npos;
      if (f.empty() || !decimal || end == f.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
        error = where + "'" + f + "' is not a number (" + "xyz"[k] + ")";
        return false;
      }
      p[k++] = v;
    }
    if (k != 3) {
      error = where + "expected 3 values x,y,z, found " + std::to_string(k);
      return false;
    }
    points.push_back(p);
  }
  if (!header_seen) {
    error = "motion file '" + name + "': no header 'x,y,z' and no waypoints";
    return false;
  }
  if (points.size() < 2) {
    error = "motion file '" + name + "': a motion needs at least 2 waypoints, found " + std::to_string(points.size());
    return false;
  }
  out = std::move(points);
  return true;
}

bool load_motion_file(const std::string& path, std::vector<Vec3>& out, std::string& error) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    error = "motion file '" + path + "': cannot be opened";
    return false;
  }
  std::ostringstream buf;
  buf << f.rdbuf();
  if (f.bad()) {
    error = "motion file '" + path + "': read error";
    return false;
  }
  return parse_motion_text(buf.str(), path, out, error);
}

}  // namespace robotenis::tools
