// The drives' set-up file parser (config::parse_drive_setup_text: the byte
// guard, toml++, the [[write]] schema, check_setup()). Properties:
//   - an error names the file;
//   - a set-up returned passes its own check and is one the CiA 402 master
//     takes: it configures with it, and plans the master's own steps plus one
//     download per write and one upload per write that asks for its read-back;
//   - every write's wire value fits its type's bytes.
#include <string>

#include "config/drive_setup_file.hpp"
#include "config/parse.hpp"
#include "drivers/can/memory_bus.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace co = robotenis::canopen;
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto r = robotenis::config::parse_drive_setup_text(text, "fuzz.toml");
  if (!r.ok()) {
    const std::string msg = robotenis::config::describe(r.error());
    FUZZ_CHECK(msg.find("fuzz.toml") != std::string::npos, "the error does not name the file: %s", msg.c_str());
    return 0;
  }
  FUZZ_CHECK(co::check_setup(*r).ok(), "%s", "a returned set-up fails check_setup()");
  std::size_t uploads = 0;
  for (std::size_t i = 0; i < r->count; ++i) {
    const co::SetupWrite& w = r->writes[i];
    const std::uint8_t bytes = co::size_of(w.type);
    FUZZ_CHECK(bytes == 4 || (co::wire_value(w) >> (8U * bytes)) == 0U, "write %zu's wire value overflows %u bytes",
               i + 1, static_cast<unsigned>(bytes));
    uploads += w.readback ? 1U : 0U;
  }
  static robotenis::can::MemoryBus bus(64);
  static robotenis::can::MemoryBusEndpoint& end = bus.attach();
  static co::Cia402Master master(end);
  co::MasterOptions options;
  options.setup = *r;
  const auto configured = master.configure(robotenis::RobotParams{}, options);
  FUZZ_CHECK(configured.ok(), "a returned set-up is refused by the CiA 402 master: %s",
             robotenis::config::describe(configured.error()).c_str());
  const std::size_t steps = master.node(0).config_steps;
  FUZZ_CHECK(steps == 19U + r->count + uploads, "the master plans %zu steps for %u writes", steps,
             static_cast<unsigned>(r->count));
  return 0;
}
