// The Linux board's self-checks: the latency histogram's statistics against a
// sorted copy of the samples, the verdict, the preflight's reading of ip's
// answer, of /sys and of the kernel's CPU lists, and the drive probe against
// three simulated CiA 402 drives on a memory bus.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "drivers/can/memory_bus.hpp"
#include "host_sim/canopen/simulated_drive_bus.hpp"
#include "host_sim/drive_side.hpp"
#include "platform/linux/drive_probe.hpp"
#include "platform/linux/latency_test.hpp"
#include "platform/linux/preflight.hpp"
#include "tools/fw/ip_link.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using namespace robotenis::platform;
using robotenis::tools::parse_ip_link_json;

namespace {

/// Deterministic lateness samples [ns]: mostly 2..40 us, a tail to 9 ms, some beyond the histogram.
std::vector<std::uint64_t> samples(std::size_t n) {
  std::vector<std::uint64_t> out;
  std::uint64_t x = 12345;
  for (std::size_t i = 0; i < n; ++i) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    const std::uint64_t r = x >> 33;
    std::uint64_t ns = 2000 + r % 38000;
    if (i % 97 == 0) ns = 40000 + r % 9000000;
    if (i % 1999 == 0) ns = 12000000 + r % 1000;
    out.push_back(ns);
  }
  return out;
}

/// Nearest-rank quantile of a sorted copy, in us: the independent reference.
double nearest_rank_us(std::vector<std::uint64_t> v, double q) {
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return static_cast<double>(v[std::max<std::size_t>(rank, 1) - 1]) / 1000.0;
}

std::string temp_root() {
  char dir[] = "/tmp/robotenis-board-XXXXXX";
  CHECK(::mkdtemp(dir) != nullptr);
  return dir;
}

void write_file(const std::string& root, const std::string& rel, const std::string& text) {
  std::string path = root;
  std::size_t from = 0;
  for (std::size_t slash = rel.find('/', from); slash != std::string::npos; slash = rel.find('/', from)) {
    path = root + "/" + rel.substr(0, slash);
    ::mkdir(path.c_str(), 0755);
    from = slash + 1;
  }
  std::ofstream(root + "/" + rel) << text;
}

const PreflightItem* find(const std::vector<PreflightItem>& items, const std::string& name) {
  for (const PreflightItem& i : items)
    if (i.name == name) return &i;
  return nullptr;
}

// ip -details -json link show dev can0 of an mcp251x HAT brought up at 1 Mbit/s.
const char* kCan0 =
    R"([{"ifindex":3,"ifname":"can0","flags":["NOARP","UP","LOWER_UP","ECHO"],"mtu":16,"qdisc":"pfifo_fast",)"
    R"("operstate":"UP","linkmode":"DEFAULT","group":"default","txqlen":10,"link_type":"can",)"
    R"("linkinfo":{"info_kind":"can","info_data":{"ctrlmode":["ONE-SHOT"],"state":"ERROR-ACTIVE",)"
    R"("berr_counter":{"tx":0,"rx":0},"restart_ms":100,"bittiming":{"bitrate":1000000,"sample_point":"0.750",)"
    R"("tq":125,"prop_seg":2,"phase_seg1":3,"phase_seg2":2,"sjw":1,"brp":1},"clock":8000000}}}])";

}  // namespace

TEST_GROUP(LatencyHistogram){};

TEST(LatencyHistogram, QuantilesAreTheNearestRankRoundedUpToTheBin) {
  const std::vector<std::uint64_t> v = samples(20000);
  auto h = std::make_unique<LatencyHistogram>();
  for (const std::uint64_t ns : v) h->add(ns);
  LONGS_EQUAL(v.size(), h->samples());
  DOUBLES_EQUAL(static_cast<double>(*std::min_element(v.begin(), v.end())) / 1000.0, h->min_us(), 1e-9);
  DOUBLES_EQUAL(static_cast<double>(*std::max_element(v.begin(), v.end())) / 1000.0, h->max_us(), 1e-9);
  for (const double q : {0.5, 0.9, 0.99, 0.999}) {
    const double truth = nearest_rank_us(v, q);
    const double got = h->quantile_us(q);
    CHECK_TEXT(got >= truth && got <= truth + 1.0, ("q " + std::to_string(q)).c_str());
  }
  // Beyond the histogram's 10 ms the quantile is the exact maximum.
  DOUBLES_EQUAL(h->max_us(), h->quantile_us(1.0), 1e-9);
}

TEST(LatencyHistogram, EmptyReadsZeroAndFails) {
  const LatencyHistogram h;
  DOUBLES_EQUAL(0.0, h.quantile_us(0.5), 0.0);
  const LatencyReport r = judge(h, 0, LatencyBudget{});
  CHECK_FALSE(r.pass);
}

TEST(LatencyHistogram, VerdictNamesTheFigureThatDecided) {
  auto h = std::make_unique<LatencyHistogram>();
  for (int i = 0; i < 10000; ++i) h->add(5000);  // 5 us
  LatencyReport r = judge(*h, 0, LatencyBudget::for_period(0.001));
  CHECK(r.pass);
  DOUBLES_EQUAL(150.0, r.budget.max_us, 1e-9);
  h->add(151000);  // one wake-up past the 150 us budget
  r = judge(*h, 0, LatencyBudget::for_period(0.001));
  CHECK_FALSE(r.pass);
  CHECK(r.verdict.find("worst") != std::string::npos);
  auto t = std::make_unique<LatencyHistogram>();
  for (int i = 0; i < 990; ++i) t->add(5000);
  for (int i = 0; i < 10; ++i) t->add(20000);  // 1 % at 20 us: p99.9 above 15 us, max within 150 us
  r = judge(*t, 0, LatencyBudget::for_period(0.001));
  CHECK_FALSE(r.pass);
  CHECK(r.verdict.find("p99.9") != std::string::npos);
}

TEST(LatencyHistogram, RefusesADurationOutsideItsRange) {
  std::vector<std::string> w;
  LatencyTestOptions o;
  o.seconds = 0.0;
  CHECK_FALSE(run_latency_test(o, w).ok());
  o.seconds = std::nan("");
  CHECK_FALSE(run_latency_test(o, w).ok());
}

TEST(LatencyHistogram, ARunCountsEveryPeriod) {
  std::vector<std::string> w;
  LatencyTestOptions o;
  o.seconds = 0.05;  // 50 periods of 1 ms, no real-time settings
  o.realtime.fifo_priority = 0;
  o.realtime.lock_memory = false;
  const Result<LatencyReport> r = run_latency_test(o, w);
  CHECK(r.ok());
  LONGS_EQUAL(50, r->samples);
  CHECK(r->min_us <= r->p50_us && r->p50_us <= r->p99_us + 1.0 && r->p99_us <= r->max_us + 1.0);
}

TEST_GROUP(Preflight){};

TEST(Preflight, ReadsACanLinkFromIp) {
  const CanLinkInfo l = parse_ip_link_json(kCan0);
  CHECK(l.exists);
  CHECK(l.up);
  STRCMP_EQUAL("can", l.kind.c_str());
  LONGS_EQUAL(1000000, l.bitrate);
  STRCMP_EQUAL("ERROR-ACTIVE", l.state.c_str());
  LONGS_EQUAL(100, l.restart_ms);
  const std::vector<PreflightItem> items = check_can_link("can0", l, 1000000);
  CHECK(all_pass(items));
}

TEST(Preflight, NamesWhatIsWrongWithTheLink) {
  std::string text = kCan0;
  text.replace(text.find("1000000"), 7, "500000");
  text.replace(text.find("ERROR-ACTIVE"), 12, "BUS-OFF");
  text.replace(text.find("\"UP\","), 5, "");
  text.replace(text.find("\"restart_ms\":100"), 16, "\"restart_ms\":0");
  const std::vector<PreflightItem> items = check_can_link("can0", parse_ip_link_json(text), 1000000);
  CHECK_FALSE(find(items, "can0 is up")->pass);
  CHECK_FALSE(find(items, "can0 bit rate")->pass);
  CHECK(find(items, "can0 bit rate")->detail.find("500000") != std::string::npos);
  CHECK_FALSE(find(items, "can0 controller state")->pass);
  CHECK(find(items, "can0 controller state")->fix.find("bus-off") != std::string::npos);
  CHECK_FALSE(find(items, "can0 bus-off recovery")->pass);
  for (const PreflightItem& i : items)
    if (!i.pass) CHECK_FALSE(i.fix.empty());
}

TEST(Preflight, AVirtualLinkHasNoBitTimingAndAMissingOneIsAFailure) {
  const char* vcan =
      R"([{"ifname":"vcan0","flags":["NOARP","UP","LOWER_UP"],"operstate":"UNKNOWN","linkinfo":{"info_kind":"vcan"}}])";
  CHECK(all_pass(check_can_link("vcan0", parse_ip_link_json(vcan), 1000000)));
  for (const char* bad : {"[]", "", "not json", "{\"ifname\":\"x\"}", "[1]"}) {
    const CanLinkInfo l = parse_ip_link_json(bad);
    CHECK_FALSE(l.exists);
    const std::vector<PreflightItem> items = check_can_link("can9", l, 1000000);
    LONGS_EQUAL(1, items.size());
    CHECK_FALSE(items[0].pass);
  }
  CHECK(query_ip_link("can0; rm -rf /").empty());  // not an interface name: never reaches a shell
}

TEST(Preflight, KernelAndCpuIsolationFromSys) {
  const std::string root = temp_root();
  CHECK_FALSE(check_realtime_kernel(root).pass);
  CHECK(check_realtime_kernel(root).fix.find("rt") != std::string::npos);
  write_file(root, "kernel/realtime", "1\n");
  CHECK(check_realtime_kernel(root).pass);
  CHECK(check_cpu_isolation(root, -1).pass);
  CHECK_FALSE(check_cpu_isolation(root, 1).pass);  // no isolated file
  write_file(root, "devices/system/cpu/isolated", "1,3-5\n");
  CHECK(check_cpu_isolation(root, 1).pass);
  CHECK(check_cpu_isolation(root, 4).pass);
  CHECK_FALSE(check_cpu_isolation(root, 2).pass);
  CHECK_FALSE(check_cpu_isolation(root, 6).pass);
  write_file(root, "devices/system/cpu/isolated", "\n");
  CHECK_FALSE(check_cpu_isolation(root, 0).pass);
  CHECK(check_cpu_isolation(root, 0).fix.find("isolcpus=0") != std::string::npos);
}

TEST(Preflight, ReportShowsEachItemAndTheFixUnderAFailure) {
  std::vector<PreflightItem> items(2);
  items[0] = {"a", true, "fine", ""};
  items[1] = {"b", false, "broken", "do this"};
  const std::string text = format_preflight(items);
  CHECK(text.find("[ ok ] a: fine") != std::string::npos);
  CHECK(text.find("[FAIL] b: broken") != std::string::npos);
  CHECK(text.find("fix: do this") != std::string::npos);
  CHECK_FALSE(all_pass(items));
}

TEST_GROUP(DriveProbe){};

TEST(DriveProbe, ThreeSimulatedDrivesAnswerAsCia402) {
  const RobotParams params;
  can::MemoryBus bus(64);
  can::CanBus& master = bus.attach();
  Result<std::unique_ptr<host_sim::Plant>> plant = host_sim::make_plant(params, {}, host_sim::Vec3(0, 0, 0.75));
  CHECK(plant.ok());
  host_sim::SimulatedDriveBus drives(bus, **plant, params);
  std::uint64_t now = 0;
  const auto clock = [&] { return now; };
  const auto step = [&] {
    now += 1000;
    bus.set_time_us(now);
    drives.process_frames(now);
  };
  const std::vector<PreflightItem> items = probe_drives(master, params.can.node_ids, clock, step);
  LONGS_EQUAL(3, items.size());
  for (const PreflightItem& i : items) {
    CHECK_TEXT(i.pass, (i.name + ": " + i.detail).c_str());
    CHECK(i.detail.find("profile 402") != std::string::npos);
  }
}

TEST(DriveProbe, AMissingNodeTimesOutWithItsFix) {
  const RobotParams params;
  can::MemoryBus bus(64);
  can::CanBus& master = bus.attach();
  Result<std::unique_ptr<host_sim::Plant>> plant = host_sim::make_plant(params, {}, host_sim::Vec3(0, 0, 0.75));
  CHECK(plant.ok());
  host_sim::SimulatedDriveBus drives(bus, **plant, params);
  std::uint64_t now = 0;
  const auto step = [&] {
    now += 1000;
    bus.set_time_us(now);
    drives.process_frames(now);
  };
  const std::array<std::uint8_t, kNumArms> nodes{1, 2, 9};  // no node 9 on this bus
  const std::vector<PreflightItem> items = probe_drives(
      master, nodes, [&] { return now; }, step);
  CHECK(items[0].pass);
  CHECK(items[1].pass);
  CHECK_FALSE(items[2].pass);
  CHECK(items[2].detail.find("no answer") != std::string::npos);
  CHECK(now >= 100000);  // it waited the SDO timeout, no longer than a few ticks past it
  CHECK(now <= 2 * 100000 + 10000);
}
