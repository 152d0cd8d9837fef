#include "config/toml_schema.hpp"

#include <cmath>
#include <string_view>

#include "config/parse.hpp"
#include "config/toml_guard.hpp"

namespace robotenis::config {

Result<toml::table> parse_toml_text(const std::string& text, const char* kind, const std::string& name,
                                    std::size_t max_bytes) {
  ROBOTENIS_TRY(check_toml_bytes(text, name, max_bytes, kind));
  try {
    return toml::parse(std::string_view(text), name);
  } catch (const toml::parse_error& e) {
    const std::string description(e.description());
    if (e.source().begin.line != 0) {
      return file_error(Status::kMalformed, kind, name,
                        " line " + std::to_string(e.source().begin.line) + ": " + description);
    }
    return file_error(Status::kMalformed, kind, name, ": " + description);
  }
}

bool read_number(const toml::node& n, double& out) {
  if (auto v = n.value<double>()) {
    out = *v;
    return std::isfinite(out);
  }
  return false;
}

Setter number(double& target, double scale) {
  return [&target, scale](const toml::node& n, std::string& why) {
    double v = 0.0;
    if (!read_number(n, v)) {
      why = "expected a finite number";
      return false;
    }
    target = v * scale;
    return true;
  };
}

Setter number_at_least(double& target, double min) {
  return [&target, min](const toml::node& n, std::string& why) {
    double v = 0.0;
    if (!read_number(n, v) || v < min) {
      why = "expected a finite number >= " + std::to_string(min);
      return false;
    }
    target = v;
    return true;
  };
}

Setter range(double& lo, double& hi, double scale) {
  return [&lo, &hi, scale](const toml::node& n, std::string& why) {
    std::array<double, 2> v{};
    if (!numbers(v, scale)(n, why)) return false;
    if (!(v[0] < v[1])) {
      why = "expected [min, max] with min < max";
      return false;
    }
    lo = v[0];
    hi = v[1];
    return true;
  };
}

Result<void> apply_schema(const toml::table& root, const Schema& schema) {
  for (const auto& [section_name, section_node] : root) {
    const std::string section(section_name.str());
    const auto known = schema.find(section);
    if (known == schema.end()) return make_error(Status::kInvalidArgument, "unknown section [%s]", section.c_str());
    const toml::table* table = section_node.as_table();
    if (table == nullptr) return make_error(Status::kInvalidArgument, "'%s' must be a table", section.c_str());
    for (const auto& [key_name, value] : *table) {
      const std::string key(key_name.str());
      const auto setter = known->second.find(key);
      if (setter == known->second.end()) {
        return make_error(Status::kInvalidArgument, "unknown key %s.%s", section.c_str(), key.c_str());
      }
      std::string why;
      if (!setter->second(value, why)) {
        return make_error(Status::kInvalidArgument, "%s.%s: %s", section.c_str(), key.c_str(), why.c_str());
      }
    }
  }
  return {};
}

}  // namespace robotenis::config
