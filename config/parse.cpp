#include "config/parse.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace robotenis::config {

Result<double> parse_number(const std::string& text, const std::string& what) {
  // Decimal notation only: strtod would also take hex ("0x1"), "inf", leading blanks.
  const bool decimal = text.find_first_not_of("0123456789.eE+-") == std::string::npos;
  char* end = nullptr;
  errno = 0;
  const double v = decimal ? std::strtod(text.c_str(), &end) : 0.0;
  if (!decimal || text.empty() || end == text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
    return make_error(Status::kInvalidArgument, "%s: '%s' is not a finite number", what.c_str(), text.c_str());
  }
  return v;
}

Result<double> parse_positive(const std::string& text, const std::string& what) {
  ROBOTENIS_ASSIGN_OR_RETURN(const double v, parse_number(text, what));
  if (!(v > 0.0))
    return make_error(Status::kInvalidArgument, "%s: must be greater than 0, got %s", what.c_str(), text.c_str());
  return v;
}

Result<double> parse_nonnegative(const std::string& text, const std::string& what) {
  ROBOTENIS_ASSIGN_OR_RETURN(const double v, parse_number(text, what));
  if (v < 0.0) return make_error(Status::kInvalidArgument, "%s: must be >= 0, got %s", what.c_str(), text.c_str());
  return v;
}

Result<double> parse_in_range(const std::string& text, const std::string& what, double lo, double hi) {
  ROBOTENIS_ASSIGN_OR_RETURN(const double v, parse_number(text, what));
  if (v < lo || v > hi) {
    return make_error(Status::kInvalidArgument, "%s: must be in [%g, %g], got %s", what.c_str(), lo, hi, text.c_str());
  }
  return v;
}

Result<Vec3> parse_point(const std::string& text, const std::string& what) {
  Vec3 p;
  std::size_t start = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = text.find(',', start);
    if ((k < 2) != (comma != std::string::npos)) {
      return make_error(Status::kInvalidArgument, "%s: expected X,Y,Z (three numbers in metres), got '%s'",
                        what.c_str(), text.c_str());
    }
    const std::string field = text.substr(start, k < 2 ? comma - start : std::string::npos);
    ROBOTENIS_ASSIGN_OR_RETURN(p[k], parse_number(field, what + " " + "xyz"[k]));
    start = comma + 1;
  }
  return p;
}

Result<DynamicsModel> parse_model(const std::string& text, const std::string& what) {
  DynamicsModel m = DynamicsModel::kFull;
  if (parse_dynamics_model(text.c_str(), m) != Status::kOk) {
    return make_error(Status::kInvalidArgument, "%s: '%s' is not one of full, lumped, massless", what.c_str(),
                      text.c_str());
  }
  return m;
}

Result<ControlForm> parse_control(const std::string& text, const std::string& what) {
  ControlForm f = ControlForm::kFfpdVel;
  if (parse_control_form(text.c_str(), f) != Status::kOk) {
    return make_error(Status::kInvalidArgument, "%s: '%s' is not one of ffpd, ffpd-vel, pd-vel, pd", what.c_str(),
                      text.c_str());
  }
  return f;
}

namespace {

/// `path`, or its last characters after "..." so that it takes at most `room` characters.
std::string fit_path(const std::string& path, std::size_t room) {
  constexpr std::size_t kMinShown = 24;  // a path is never cut below this
  const std::string ellipsis = "...";
  room = std::max(room, kMinShown);
  if (path.size() <= room) return path;
  return ellipsis + path.substr(path.size() - (room - ellipsis.size()));
}

}  // namespace

Error file_error(Status code, const char* kind, const std::string& path, const std::string& rest) {
  const std::size_t fixed = std::string(kind).size() + 3 + rest.size();  // the kind, a blank, two quotes, the rest
  const std::size_t room = kErrorContextSize - 1 > fixed ? kErrorContextSize - 1 - fixed : 0;
  return make_error(code, "%s '%s'%s", kind, fit_path(path, room).c_str(), rest.c_str());
}

Error in_file(const Error& e, const char* kind, const std::string& path) {
  const std::string own(e.context.data());
  Error joined = e;  // the code, arm, index, quantity and values stay
  joined.context = file_error(e.code, kind, path, own.empty() ? "" : ": " + own).context;
  return joined;
}

Result<std::string> read_regular_file(const std::string& path, const char* kind, std::size_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);  // follows symlinks; never opens the file
  if (ec || !fs::exists(st)) return file_error(Status::kIoError, kind, path, ": cannot be opened (no such file)");
  if (fs::is_directory(st)) return file_error(Status::kInvalidArgument, kind, path, ": is a directory, not a file");
  if (!fs::is_regular_file(st)) {
    return file_error(Status::kInvalidArgument, kind, path,
                      ": is not a regular file (a FIFO, a device or a socket): refused");
  }
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) return file_error(Status::kIoError, kind, path, ": cannot be opened");
  if (size > max_bytes) {
    return file_error(Status::kInvalidArgument, kind, path,
                      ": larger than the limit of " + std::to_string(max_bytes) + " bytes");
  }
  std::ifstream f(path, std::ios::binary);
  if (!f) return file_error(Status::kIoError, kind, path, ": cannot be opened");
  // Read at most one byte past the limit: a file that grew meanwhile is still refused. The
  // buffer grows with what is read (the size seen is its first guess), not to the limit: a limit
  // of a gigabyte (a log) costs nothing for a file of a few megabytes.
  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(size) + 1);
  constexpr std::size_t kChunk = std::size_t{64} * 1024U;
  char chunk[kChunk];
  while (bytes.size() <= max_bytes && f.read(chunk, static_cast<std::streamsize>(kChunk)).gcount() > 0) {
    bytes.append(chunk, static_cast<std::size_t>(f.gcount()));
  }
  if (f.bad()) return file_error(Status::kIoError, kind, path, ": read error");
  if (bytes.size() > max_bytes) {
    return file_error(Status::kInvalidArgument, kind, path,
                      ": larger than the limit of " + std::to_string(max_bytes) + " bytes");
  }
  return bytes;
}

std::string describe(const Error& e, const char* index_name) {
  char buf[320];
  return format_error(e, index_name, buf, sizeof buf);
}

}  // namespace robotenis::config
