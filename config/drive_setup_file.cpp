#include "config/drive_setup_file.hpp"

#include <optional>

#include <toml++/toml.h>

#include "config/parse.hpp"
#include "config/toml_schema.hpp"

namespace robotenis::config {
namespace {

constexpr const char* kKind = "drive set-up file";

std::optional<canopen::SdoType> parse_type(const std::string& t) {
  using canopen::SdoType;
  for (SdoType s : {SdoType::kU8, SdoType::kU16, SdoType::kU32, SdoType::kI8, SdoType::kI16, SdoType::kI32}) {
    if (t == canopen::to_string(s)) return s;
  }
  return std::nullopt;
}

/// An integer key of `table`, or an error naming it; absent: `fallback` (or an error if there is none).
Result<std::int64_t> integer(const toml::table& table, const char* key, std::optional<std::int64_t> fallback) {
  const toml::node* n = table.get(key);
  if (n == nullptr) {
    if (fallback) return *fallback;
    return make_error(Status::kInvalidArgument, "missing key '%s'", key);
  }
  const std::optional<std::int64_t> v = n->value_exact<std::int64_t>();
  if (!v) return make_error(Status::kInvalidArgument, "%s: expected a whole number (decimal or 0x hex)", key);
  return *v;
}

Result<canopen::SetupWrite> read_write(const toml::table& t) {
  for (const auto& [key, value] : t) {
    const std::string k(key.str());
    if (k != "name" && k != "index" && k != "subindex" && k != "type" && k != "value" && k != "readback") {
      return make_error(Status::kInvalidArgument, "unknown key '%s'", k.c_str());
    }
  }
  canopen::SetupWrite w;
  ROBOTENIS_ASSIGN_OR_RETURN(const std::int64_t index, integer(t, "index", std::nullopt));
  if (index < 1 || index > 0xFFFF)
    return make_error(Status::kInvalidArgument, "index: not an object index 0x0001..0xFFFF");
  ROBOTENIS_ASSIGN_OR_RETURN(const std::int64_t sub, integer(t, "subindex", 0));
  if (sub < 0 || sub > 0xFF) return make_error(Status::kInvalidArgument, "subindex: not 0..255");
  const std::optional<std::string> type = t["type"].value<std::string>();
  if (!type) return make_error(Status::kInvalidArgument, "missing key 'type' (u8 u16 u32 i8 i16 i32)");
  const std::optional<canopen::SdoType> st = parse_type(*type);
  if (!st) return make_error(Status::kInvalidArgument, "type: '%s' is not one of u8 u16 u32 i8 i16 i32", type->c_str());
  ROBOTENIS_ASSIGN_OR_RETURN(const std::int64_t value, integer(t, "value", std::nullopt));
  if (const toml::node* rb = t.get("readback")) {
    const std::optional<bool> b = rb->value_exact<bool>();
    if (!b) return make_error(Status::kInvalidArgument, "readback: expected true or false");
    w.readback = *b;
  }
  if (const toml::node* nm = t.get("name"); nm != nullptr && !nm->is_string()) {
    return make_error(Status::kInvalidArgument, "name: expected a string");
  }
  w.index = static_cast<std::uint16_t>(index);
  w.subindex = static_cast<std::uint8_t>(sub);
  w.type = *st;
  w.value = value;
  ROBOTENIS_TRY(canopen::check_setup_write(w));
  return w;
}

Result<canopen::DriveSetup> read_setup(const toml::table& root) {
  canopen::DriveSetup setup;
  for (const auto& [key, value] : root) {
    if (key.str() != "write") {
      return make_error(Status::kInvalidArgument, "unknown key '%s' (the file holds [[write]] tables)",
                        std::string(key.str()).c_str());
    }
  }
  const toml::node* writes = root.get("write");
  if (writes == nullptr) return setup;  // no drive-specific writes: the master's set-up alone
  const toml::array* arr = writes->as_array();
  if (arr == nullptr || !arr->is_array_of_tables()) {
    return make_error(Status::kInvalidArgument, "'write' must be [[write]] tables");
  }
  if (arr->size() > canopen::kMaxSetupWrites) {
    return make_error(Status::kCapacityExceeded, "%zu writes, at most %zu", arr->size(), canopen::kMaxSetupWrites);
  }
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::table* table = arr->get(i) != nullptr ? arr->get(i)->as_table() : nullptr;
    if (table == nullptr) return make_error(Status::kInvalidArgument, "write %zu: not a table", i + 1);
    Result<canopen::SetupWrite> w = read_write(*table);
    if (!w.ok()) {
      const std::optional<std::string> name = (*table)["name"].value<std::string>();
      return with_context(w.error(), "write %zu%s%s%s", i + 1, name ? " (" : "", name ? name->c_str() : "",
                          name ? ")" : "");
    }
    setup.writes[setup.count++] = *w;
  }
  return setup;
}

}  // namespace

Result<canopen::DriveSetup> parse_drive_setup_text(const std::string& text, const std::string& name) {
  ROBOTENIS_ASSIGN_OR_RETURN(const toml::table root, parse_toml_text(text, kKind, name, kMaxDriveSetupFileBytes));
  Result<canopen::DriveSetup> setup = read_setup(root);
  if (!setup.ok()) return in_file(setup.error(), kKind, name);
  return setup;
}

Result<canopen::DriveSetup> load_drive_setup_file(const std::string& path) {
  ROBOTENIS_ASSIGN_OR_RETURN(const std::string text, read_regular_file(path, kKind, kMaxDriveSetupFileBytes));
  return parse_drive_setup_text(text, path);
}

}  // namespace robotenis::config
