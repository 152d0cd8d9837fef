#include "tools/cli/cli_common.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace robotenis::tools {
namespace {

constexpr std::size_t kMaxInterfaceName = 15;  // IFNAMSIZ - 1

}  // namespace

Result<void> check_output_file(const std::string& path, const std::string& option) {
  if (path.empty()) return {};
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT, 0644);  // no O_TRUNC: an existing file keeps its data
  if (fd < 0) {
    return make_error(Status::kIoError, "%s: cannot write '%s': %s", option.c_str(), path.c_str(),
                      std::strerror(errno));
  }
  ::close(fd);
  return {};
}

Result<void> check_interface_name(const std::string& iface, const std::string& option) {
  if (iface.empty() || iface.size() > kMaxInterfaceName) {
    return make_error(Status::kInvalidArgument, "%s: '%s' is not an interface name (1 to 15 characters)",
                      option.c_str(), iface.c_str());
  }
  return {};
}

}  // namespace robotenis::tools
