#include "outputs.hpp"

#include "tools/cli/cli_main.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "host_sim/simulation.hpp"

namespace robotenis::tools {

namespace {

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

Result<void> write_json(const std::string& path, const Json& j) {
  const std::string tmp = host_sim::replaceable_file(path) ? path + ".tmp" : path;
  {
    std::ofstream f(tmp);
    f << j.dump(2) << "\n";
    f.flush();
    if (!f) {
      if (tmp != path) (void)std::remove(tmp.c_str());
      return make_error(Status::kIoError, "cannot write '%s'", path.c_str());
    }
  }
  if (tmp != path && std::rename(tmp.c_str(), path.c_str()) != 0) {
    (void)std::remove(tmp.c_str());
    return make_error(Status::kIoError, "cannot write '%s': %s", path.c_str(), std::strerror(errno));
  }
  return {};
}

Result<void> check_plot_dir(const std::string& dir, const char* option) {
  if (dir.empty()) return {};
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    return make_error(Status::kIoError, "%s: cannot create '%s': %s", option, dir.c_str(), std::strerror(errno));
  }
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || ::access(dir.c_str(), W_OK) != 0) {
    return make_error(Status::kIoError, "%s: '%s' is not a writable folder", option, dir.c_str());
  }
  return {};
}

std::string plot_script(const char* name) {
  const std::string in_tree = std::string(ROBOTENIS_SOURCE_DIR) + "/tools/" + name;
  return ::access(in_tree.c_str(), R_OK) == 0 ? in_tree : std::string("/usr/share/robotenis/") + name;
}

Result<void> run_plotter(const char* script, const std::vector<std::string>& args) {
  std::string cmd = "/usr/bin/python3 " + shell_quote(plot_script(script));
  for (const std::string& a : args) cmd += " " + shell_quote(a);
  cmd += " >/dev/null";
  if (std::system(cmd.c_str()) != 0) return make_error(Status::kIoError, "plotting failed (%s)", cmd.c_str());
  return {};
}

int exit_status(const host_sim::StopReport& r) {
  if (r.outcome == "uncontrolled") return kExitUncontrolled;
  if (r.outcome == "controlled_stop") return kExitStopped;
  return 0;
}

}  // namespace robotenis::tools
