// The robot file parser (config::parse_robot_text: the byte guard, toml++, the
// schema, validate(), the bus capacity). Built with assertions on (-UNDEBUG),
// toml++'s own TOML_ASSERTs run too. Properties:
//   - an error names the file;
//   - a robot returned passes its own validation (validate(), check_bus_capacity)
//     and is one the rest of the system takes: the CiA 402 master configures
//     for it, and its velocity limit and joint range fit the 32-bit objects.
#include <cmath>
#include <string>

#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "drivers/can/memory_bus.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto r = robotenis::config::parse_robot_text(text, "fuzz.toml");
  if (!r.ok()) {
    const std::string msg = robotenis::config::describe(r.error());
    FUZZ_CHECK(msg.find("fuzz.toml") != std::string::npos, "the error does not name the file: %s", msg.c_str());
    return 0;
  }
  FUZZ_CHECK(robotenis::validate(*r).ok(), "a returned robot fails validate()");
  FUZZ_CHECK(robotenis::config::check_bus_capacity(*r).ok(), "a returned robot overloads its bus");
  static robotenis::can::MemoryBus bus(64);
  static robotenis::can::MemoryBusEndpoint& end = bus.attach();
  static robotenis::canopen::Cia402Master master(end);
  const auto configured = master.configure(*r);
  FUZZ_CHECK(configured.ok(), "a returned robot is refused by the CiA 402 master: %s",
             robotenis::config::describe(configured.error()).c_str());
  std::int32_t counts = 0;
  FUZZ_CHECK(master.units().rad_s_to_counts_s(r->drive.velocity_limit_rad_s, counts) == robotenis::Status::kOk, "%s",
             "");
  FUZZ_CHECK(counts < INT32_MAX, "the velocity limit saturates the 32-bit target velocity");
  return 0;
}
