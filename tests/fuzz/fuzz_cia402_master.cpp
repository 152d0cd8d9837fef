// The CiA 402 master (drivers/canopen/cia402_master.*) on a bus it shares with
// the three simulated drives (host_sim/canopen/simulated_drive.*), with a SYNC
// clock of 1 ms plus up to 50 us of jitter. The input decides, tick by tick,
// which frames on the way to the master are dropped, corrupted, duplicated, or
// joined by arbitrary or forged ones (TPDO1, heartbeat, boot-up, EMCY, SDO
// response), whether the bus is bus-off, and the controller's command (enable,
// velocities up to 2.5 x the drive's limit, sometimes far beyond). Properties,
// checked against the frames that really crossed the bus:
//   - it never commands a drive it has not enabled: a non-zero target velocity
//     only with enable asked and to a drive whose last statusword the master
//     took said Operation enabled; controlword Enable operation only to a
//     drive that said Switched on or Operation enabled;
//   - it never sends a velocity reference outside the drive's limit
//     (|target| <= velocity_limit x counts per rad, rounded);
//   - only the CiA 402 commands it knows in the controlword, and at most one
//     SYNC a cycle, after that cycle's RPDOs;
//   - it counts every frame it drops: every frame it took is either used (a
//     well-formed TPDO1 or SDO response of one of its drives) or counted as
//     malformed, unexpected, heartbeat, EMCY or unanswered SDO response;
//     frames_received is the number of frames it took.
#include <cmath>
#include <memory>

#include "drivers/canopen/cia402_master.hpp"
#include "fake_bus.hpp"
#include "fuzz_check.hpp"
#include "host_sim/canopen/simulated_drive.hpp"

namespace {

using robotenis::Status;
using robotenis::can::Frame;
using robotenis::fuzz::FakeBus;
using robotenis::fuzz::FuzzInput;
namespace co = robotenis::canopen;
namespace hs = robotenis::host_sim;

constexpr int kTicks = 150;  // bring-up takes 24, enabling a few more: the rest is operation
constexpr int kArms = robotenis::kNumArms;

struct World {
  robotenis::RobotParams params{};
  FakeBus master_bus;
  std::array<FakeBus, kArms> drive_bus;
  co::Cia402Master master{master_bus};
  std::array<std::unique_ptr<hs::SimulatedCia402Drive>, kArms> drives;
  std::array<std::uint16_t, kArms> last_sw{};  // last statusword the master took, per axis
  std::array<bool, kArms> seen_sw{};
};

int axis_of(const World& w, std::uint8_t node) {
  for (int i = 0; i < kArms; ++i)
    if (w.params.can.node_ids[static_cast<std::size_t>(i)] == node) return i;
  return -1;
}

/// A frame the input forges: well formed for one of the drives, or anything.
Frame forge(FuzzInput& in, const World& w) {
  const std::uint8_t kind = in.u8() % 8;
  const std::uint8_t node =
      (in.u8() % 4 == 0) ? in.u8() : w.params.can.node_ids[static_cast<std::size_t>(in.u8() % kArms)];
  switch (kind) {
    case 0: return co::encode_tpdo1(node, co::Tpdo1{in.u16(), static_cast<std::int32_t>(in.u32())});
    case 1: return co::encode_heartbeat(node, static_cast<co::NmtState>(in.u8() % 2 ? 0x05 : 0x00));
    case 2: {
      co::Emcy e;
      e.error_code = in.u16();
      return co::encode_emcy(node, e);
    }
    case 3: {
      co::SdoMessage m;
      m.kind = in.boolean() ? co::SdoKind::kDownloadResponse : co::SdoKind::kAbort;
      m.index = in.u16();
      m.subindex = in.u8();
      m.abort_code = in.u32();
      Frame f;
      (void)co::encode_sdo_response(static_cast<std::uint8_t>(1 + node % 127), m, f);
      return f;
    }
    default: {
      Frame f;
      f.id = in.u16() & 0x7FFU;
      f.extended = in.u8() == 0xFF;
      f.dlc = static_cast<std::uint8_t>(in.u8() % 10);  // 9: a bad length
      for (auto& b : f.data) b = in.u8();
      return f;
    }
  }
}

/// The drives' frames to the master, through the input's faults, plus forged ones.
void to_master(FuzzInput& in, World& w) {
  for (auto& bus : w.drive_bus) {
    for (std::size_t k = 0; k < bus.sent_count(); ++k) {
      Frame f = bus.sent(k);
      const std::uint8_t op = in.u8();
      if (op >= 250) continue;  // lost
      if (op >= 245) f.data[op % 8] = static_cast<std::uint8_t>(f.data[op % 8] ^ in.u8());
      if (op >= 240 && op < 245) (void)w.master_bus.queue(f);  // duplicated
      (void)w.master_bus.queue(f);
    }
    bus.clear_sent();
  }
  const auto extra = static_cast<std::uint8_t>(in.u8() % 16 < 12 ? 0 : in.u8() % 8);
  for (std::uint8_t k = 0; k < extra; ++k) (void)w.master_bus.queue(forge(in, w));
}

void check_read(World& w, const co::MasterStats& before) {
  const co::MasterStats& s = w.master.stats();
  const std::size_t taken = w.master_bus.taken_count();
  std::size_t usable = 0;  // frames the master may use without counting them
  for (std::size_t k = 0; k < taken; ++k) {
    const Frame& f = w.master_bus.taken(k);
    std::uint8_t node = 0;
    co::Tpdo1 t;
    co::SdoMessage m;
    if (co::decode_tpdo1(f, node, t) == Status::kOk && axis_of(w, node) >= 0) {
      ++usable;
      const auto a = static_cast<std::size_t>(axis_of(w, node));
      w.last_sw[a] = t.statusword;
      w.seen_sw[a] = true;
    } else if (co::decode_sdo_response(f, node, m) == Status::kOk && axis_of(w, node) >= 0) {
      ++usable;
    }
  }
  w.master_bus.clear_taken();
  FUZZ_CHECK(s.frames_received - before.frames_received == taken, "took %zu, counted %llu", taken,
             static_cast<unsigned long long>(s.frames_received - before.frames_received));
  const std::uint64_t counted = (s.malformed_frames - before.malformed_frames) +
                                (s.unexpected_frames - before.unexpected_frames) +
                                (s.heartbeats_received - before.heartbeats_received) +
                                (s.emcy_received - before.emcy_received) + (s.sdo_unexpected - before.sdo_unexpected);
  FUZZ_CHECK(counted + usable >= taken && counted <= taken, "took %zu frames, %zu usable, %llu counted", taken, usable,
             static_cast<unsigned long long>(counted));
}

bool known_controlword(std::uint16_t cw) {
  return cw == co::kCwDisableVoltage || cw == co::kCwQuickStop || cw == co::kCwShutdown || cw == co::kCwSwitchOn ||
         cw == co::kCwEnableOperation || cw == co::kCwFaultReset;
}

void check_write(const World& w, const robotenis::DriveCommand& cmd) {
  const double limit_counts = w.params.drive.velocity_limit_rad_s * w.master.units().counts_per_rad();
  bool sync_seen = false;
  for (std::size_t k = 0; k < w.master_bus.sent_count(); ++k) {
    const Frame& f = w.master_bus.sent(k);
    std::uint8_t node = 0;
    co::Rpdo1 r;
    if (co::decode_sync(f) == Status::kOk) {
      FUZZ_CHECK(!sync_seen, "two SYNCs in one cycle");
      sync_seen = true;
      continue;
    }
    if (co::decode_rpdo1(f, node, r) != Status::kOk) continue;
    FUZZ_CHECK(!sync_seen, "an RPDO1 after the SYNC");
    const int a = axis_of(w, node);
    FUZZ_CHECK(a >= 0, "an RPDO1 to node %u, not a drive of this robot", node);
    FUZZ_CHECK(known_controlword(r.controlword), "controlword 0x%04x", r.controlword);
    const auto ax = static_cast<std::size_t>(a);
    const co::PowerState said = w.seen_sw[ax] ? co::decode_statusword(w.last_sw[ax]) : co::PowerState::kUnknown;
    if (r.controlword == co::kCwEnableOperation) {
      FUZZ_CHECK(said == co::PowerState::kSwitchedOn || said == co::PowerState::kOperationEnabled,
                 "Enable operation to axis %d, which said %s", a + 1, co::to_string(said));
    }
    if (r.target_velocity_counts_s != 0) {
      FUZZ_CHECK(cmd.enable && said == co::PowerState::kOperationEnabled,
                 "velocity %d counts/s to axis %d (enable %d), which said %s", r.target_velocity_counts_s, a + 1,
                 cmd.enable, co::to_string(said));
    }
    FUZZ_CHECK(std::fabs(static_cast<double>(r.target_velocity_counts_s)) <= std::floor(limit_counts + 0.5),
               "velocity %d counts/s to axis %d, limit %.0f", r.target_velocity_counts_s, a + 1, limit_counts);
  }
}

robotenis::DriveCommand command(FuzzInput& in, const World& w) {
  robotenis::DriveCommand cmd;
  const std::uint8_t c = in.u8();
  cmd.enable = c < 224 || in.empty();
  for (auto& v : cmd.velocity_rad_s) {
    const auto step = static_cast<std::int8_t>(in.u8());
    v = step / 50.0 * w.params.drive.velocity_limit_rad_s;  // up to 2.5 x the limit
    if (c % 64 == 1) v *= 1e9;                              // far beyond
  }
  return cmd;
}

void tick(FuzzInput& in, World& w, int t) {
  const std::uint64_t now = static_cast<std::uint64_t>(t) * 1000U + in.u8() % 51U;
  for (std::size_t i = 0; i < w.drives.size(); ++i) {
    w.drives[i]->process(now);
    w.drives[i]->set_position_counts(static_cast<std::int64_t>(t) * 37 * static_cast<std::int64_t>(i + 1));
    w.drives[i]->publish_feedback();
  }
  to_master(in, w);
  const std::uint8_t b = in.u8();
  w.master_bus.set_error_state(b == 0xFE ? robotenis::can::ErrorState::kBusOff
                                         : robotenis::can::ErrorState::kErrorActive);
  w.master_bus.refuse_sends = b == 0xFD;
  const co::MasterStats before = w.master.stats();
  robotenis::DriveFeedback fb;
  (void)w.master.read(now, fb);
  check_read(w, before);
  const robotenis::DriveCommand cmd = command(in, w);
  w.master_bus.clear_sent();
  (void)w.master.write(now, cmd);
  check_write(w, cmd);
  for (std::size_t k = 0; k < w.master_bus.sent_count(); ++k) {
    for (auto& bus : w.drive_bus) {
      if (in.u8() < 252) (void)bus.queue(w.master_bus.sent(k));
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  auto w = std::make_unique<World>();
  FUZZ_CHECK(w->master.configure(w->params).ok(), "the reference robot");
  for (std::size_t i = 0; i < w->drives.size(); ++i) {
    hs::SimDriveOptions o;
    o.node_id = w->params.can.node_ids[i];
    o.drive = w->params.drive;
    w->drives[i] = std::make_unique<hs::SimulatedCia402Drive>(w->drive_bus[i], o);
  }
  for (int t = 0; t < kTicks; ++t) tick(in, *w, t);
  return 0;
}
