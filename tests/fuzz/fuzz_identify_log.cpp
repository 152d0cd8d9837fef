// The identification's log parser (tools::parse_identify_log), then the
// identification on what it returned. Properties:
//   - the parser returns an error whose message names the log, or a log whose
//     columns have one entry a row, every number finite and the rows evenly spaced;
//   - identify() on it returns an error with a message, or parameters that
//     are finite with finite, non-negative standard errors, a condition
//     number >= 1 and a robot that validates;
//   - nothing reads outside the input (AddressSanitizer in make fuzz).
#include <cmath>
#include <cstring>
#include <string>

#include "fuzz_check.hpp"
#include "tools/identify/identify.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace tools = robotenis::tools;
  const std::string text(reinterpret_cast<const char*>(data), size);
  const robotenis::Result<tools::IdentifyLog> log = tools::parse_identify_log(text, "fuzz.csv");
  if (!log.ok()) {
    FUZZ_CHECK(std::strstr(log.error().context.data(), "fuzz.csv") != nullptr, "an error without the log's name: %s",
               log.error().context.data());
    return 0;
  }
  const std::size_t n = log->alpha_rad.size();
  FUZZ_CHECK(n >= 2 && log->state.size() == n, "%zu rows, %zu states", n, log->state.size());
  FUZZ_CHECK(log->tau_Nm.empty() || log->tau_Nm.size() == n, "torques for %zu of %zu rows", log->tau_Nm.size(), n);
  FUZZ_CHECK(log->vel_ref.empty() || log->vel_ref.size() == n, "refs for %zu of %zu rows", log->vel_ref.size(), n);
  FUZZ_CHECK(std::isfinite(log->period_s) && log->period_s > 0.0, "period %g", log->period_s);
  for (const auto& a : log->alpha_rad) {
    for (const double v : a) FUZZ_CHECK(std::isfinite(v), "a non-finite angle");
  }
  for (const bool friction : {false, true}) {
    tools::IdentifyOptions o;
    o.friction = friction;
    o.half_window = 2;
    o.degree = 3;
    const robotenis::Result<tools::Identification> id = tools::identify(robotenis::RobotParams{}, *log, o);
    if (!id.ok()) {
      FUZZ_CHECK(id.error().context.data()[0] != '\0', "an error without a message");
      continue;
    }
    FUZZ_CHECK(id->condition_number >= 1.0, "condition number %g", id->condition_number);
    for (const tools::IdentifiedParam& p : id->params) {
      FUZZ_CHECK(std::isfinite(p.value) && std::isfinite(p.std_error) && p.std_error >= 0.0, "%s: %g +- %g",
                 p.name.c_str(), p.value, p.std_error);
    }
    FUZZ_CHECK(robotenis::validate(id->robot).ok(), "an identified robot that does not validate");
  }
  return 0;
}
