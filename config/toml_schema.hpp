// What the TOML files (the robot file, the scene file, the drives' set-up
// file) share: parsing a file's text through the guard into a table with an
// error that names the file and the line, and a schema of sections and keys,
// each key a setter that checks its value and writes it into the caller's
// structure. Unknown sections and keys, wrong types and non-finite numbers are
// errors naming "<section>.<key>".
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <map>
#include <string>

#include <toml++/toml.h>

#include "core/status.hpp"

namespace robotenis::config {

/// The table of `text` (the file `name`, of kind `kind`: "robot file", ...),
/// after check_toml_bytes with `max_bytes`.
/// @retval kMalformed  not TOML (the line and toml++'s description), or refused by the guard
Result<toml::table> parse_toml_text(const std::string& text, const char* kind, const std::string& name,
                                    std::size_t max_bytes);

/// Sets one parameter from a TOML value; on a wrong value returns false with `why`.
using Setter = std::function<bool(const toml::node&, std::string&)>;
using Schema = std::map<std::string, std::map<std::string, Setter>>;

/// A finite number (an integer or a float) into `out`.
bool read_number(const toml::node& n, double& out);
/// A finite number, times `scale`, into `target`.
Setter number(double& target, double scale = 1.0);
/// A finite number >= `min`.
Setter number_at_least(double& target, double min);
/// [min, max] with min < max, times `scale`.
Setter range(double& lo, double& hi, double scale = 1.0);

/// An array of N finite numbers, times `scale`.
template <std::size_t N>
Setter numbers(std::array<double, N>& target, double scale = 1.0) {
  return [&target, scale](const toml::node& n, std::string& why) {
    const toml::array* arr = n.as_array();
    if (arr == nullptr || arr->size() != N) {
      why = "expected an array of " + std::to_string(N) + " numbers";
      return false;
    }
    std::array<double, N> v{};
    for (std::size_t i = 0; i < N; ++i) {
      if (!read_number(*arr->get(i), v[i])) {
        why = "element " + std::to_string(i + 1) + " is not a finite number";
        return false;
      }
    }
    for (std::size_t i = 0; i < N; ++i) target[i] = v[i] * scale;
    return true;
  };
}

/// Every key of `root` through the schema; "<section>.<key>: <why>" on the first bad one.
/// @retval kInvalidArgument  an unknown section or key, a section that is no table, a wrong value
Result<void> apply_schema(const toml::table& root, const Schema& schema);

}  // namespace robotenis::config
