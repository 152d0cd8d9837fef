// pil_plant: the host side of the processor-in-the-loop run. The software
// plant and three simulated CiA 402 drives (as `robotenis sim --bus can`
// wires them, on an in-memory CAN bus), joined to the firmware in QEMU by the
// SLCAN link on a Unix socket (QEMU's UART1 chardev connects to it).
//
//   pil_plant SOCKET TRUTH.csv
//
// The plant paces time. Period k: it sends the drives' frames, then a SYNC
// (whose arrival ticks the firmware); the firmware answers with NMT/SDO,
// RPDO1 x 3 and its own SYNC, which the drives latch; the plant then
// integrates the period. It logs the plant's truth at the start of every
// period (the rows of `robotenis sim --log`), and ends when QEMU closes the
// link. Prints "ready" on stdout once it listens.
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "can/slcan.hpp"
#include "drivers/can/memory_bus.hpp"
#include "drivers/canopen/codec.hpp"
#include "host_sim/canopen/simulated_drive_bus.hpp"
#include "host_sim/plant.hpp"

using namespace robotenis;
using robotenis::host_sim::Vec3;
namespace slcan = robotenis::mcu::slcan;

namespace {

constexpr std::uint64_t kPeriod_us = 1000;
constexpr std::size_t kBusQueue = 64;

struct Row {
  Vec3 p_m;
  std::array<double, kNumArms> torque_Nm;
};

int listen_on(const char* path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path) >= static_cast<int>(sizeof addr.sun_path)) {
    (void)std::fprintf(stderr, "pil_plant: socket path too long: %s\n", path);
    return -1;
  }
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ::unlink(path);
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 1) != 0) {
    std::fprintf(stderr, "pil_plant: cannot listen on %s: %s\n", path, std::strerror(errno));
    return -1;
  }
  return fd;
}

bool write_all(int fd, const std::string& s) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::send(fd, s.data() + done, s.size() - done, MSG_NOSIGNAL);
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

std::string line_of(const can::Frame& f) {
  char buf[slcan::kMaxLine];
  return std::string(buf, slcan::encode(f, buf, sizeof buf));
}

class PilPlant {
 public:
  PilPlant() : bus_(kBusQueue, kBusQueue), bridge_(bus_.attach()) {}

  bool setup() {
    host_sim::PlantOptions options;
    options.brakes = true;  // the robot's holding brakes in the dynamics, as the host simulation's robot has them
    if (!plant_.configure(params_, options).ok()) return false;
    if (!plant_.reset(Vec3(0.0, 0.0, 0.75)).ok()) return false;  // the table-tennis motion's first point
    drives_ = std::make_unique<host_sim::SimulatedDriveBus>(bus_, plant_, params_);
    drives_->set_brakes(true);  // as robotenis sim --bus can: the arms held while the drives come up
    return true;
  }

  /// One line from the firmware (without its CR). @return what to send back
  std::string on_line(const std::string& line) {
    if (!line.empty() && (line[0] == 'S' || line[0] == 'O' || line[0] == 'C')) {
      opened_ = opened_ || line[0] == 'O';
      return opened_ && line[0] == 'O' ? std::string("\r") + start_period() : "\r";
    }
    can::Frame f;
    if (!slcan::decode_frame(line.data(), line.size(), f)) {
      ++malformed_;
      return "\a";
    }
    (void)bridge_.send(f);  // to the drives, stamped with the period's time
    return f.id == canopen::kCobSync && f.dlc == 0 ? end_period() : "";
  }

  const std::vector<Row>& rows() const { return rows_; }
  std::uint64_t malformed() const { return malformed_; }

 private:
  /// The start of period k: the bus at t_k, then the SYNC that ticks the firmware.
  std::string start_period() {
    bus_.set_time_us(period_ * kPeriod_us);
    can::Frame sync;
    sync.id = canopen::kCobSync;
    return line_of(sync);
  }

  /// The firmware's SYNC closed period k: log, integrate, answer, start k+1.
  std::string end_period() {
    const host_sim::PlantTruth& t = plant_.truth();
    rows_.push_back({t.p_m, t.drive_torque_Nm});
    drives_->advance_one_tick(period_ * kPeriod_us);
    std::string out;
    can::Frame f;
    while (bridge_.receive(f) == Status::kOk) out += line_of(f);
    ++period_;
    return out + start_period();
  }

  RobotParams params_{};
  host_sim::Plant plant_;
  can::MemoryBus bus_;
  can::CanBus& bridge_;
  std::unique_ptr<host_sim::SimulatedDriveBus> drives_;
  std::vector<Row> rows_;
  std::uint64_t period_ = 0;
  std::uint64_t malformed_ = 0;
  bool opened_ = false;
};

bool serve(int conn, PilPlant& pil) {
  std::string pending;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(conn, buf, sizeof buf);
    // QEMU closes the link when the firmware exits, perhaps before it read the last SYNC.
    if (n <= 0) return n == 0 || errno == ECONNRESET;
    pending.append(buf, static_cast<std::size_t>(n));
    std::string reply;
    std::size_t cr;
    while ((cr = pending.find('\r')) != std::string::npos) {
      reply += pil.on_line(pending.substr(0, cr));
      pending.erase(0, cr + 1);
    }
    if (!reply.empty() && !write_all(conn, reply)) return errno == EPIPE || errno == ECONNRESET;
  }
}

bool write_truth(const char* path, const std::vector<Row>& rows) {
  FILE* f = std::fopen(path, "w");
  if (f == nullptr) return false;
  std::fputs("k,x,y,z,torque1,torque2,torque3\n", f);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    std::fprintf(f, "%zu,%.12g,%.12g,%.12g,%.9g,%.9g,%.9g\n", k, r.p_m.x(), r.p_m.y(), r.p_m.z(), r.torque_Nm[0],
                 r.torque_Nm[1], r.torque_Nm[2]);
  }
  return std::fclose(f) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: pil_plant SOCKET TRUTH.csv\n");
    return 2;
  }
  PilPlant pil;
  if (!pil.setup()) {
    std::fprintf(stderr, "pil_plant: the plant did not configure\n");
    return 1;
  }
  const int fd = listen_on(argv[1]);
  if (fd < 0) return 1;
  std::printf("ready\n");
  (void)std::fflush(stdout);  // the peer waits for this line; a failure shows as its time-out
  const int conn = ::accept(fd, nullptr, nullptr);
  const bool ok = conn >= 0 && serve(conn, pil);
  if (conn >= 0) ::close(conn);
  ::close(fd);
  ::unlink(argv[1]);
  std::printf("pil_plant: %zu periods; %llu malformed lines\n", pil.rows().size(),
              static_cast<unsigned long long>(pil.malformed()));
  return ok && write_truth(argv[2], pil.rows()) ? 0 : 1;
}
