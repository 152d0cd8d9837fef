#include "tools/fw/ip_link.hpp"

#include <cstdint>

#include <nlohmann/json.hpp>

namespace robotenis::tools {
namespace {

/// The member `key` of the object `o`, or nullptr (not an object, no such member).
const nlohmann::json* member(const nlohmann::json& o, const char* key) {
  if (!o.is_object()) return nullptr;
  const auto it = o.find(key);
  return it == o.end() ? nullptr : &*it;
}

std::string text_of(const nlohmann::json* v) {
  const std::string* s = v != nullptr ? v->get_ptr<const std::string*>() : nullptr;
  return s != nullptr ? *s : std::string();
}

std::uint32_t number_of(const nlohmann::json* v) {
  const std::uint64_t* n = v != nullptr ? v->get_ptr<const std::uint64_t*>() : nullptr;
  return n != nullptr && *n <= UINT32_MAX ? static_cast<std::uint32_t>(*n) : 0U;
}

}  // namespace

platform::CanLinkInfo parse_ip_link_json(const std::string& json_text) {
  platform::CanLinkInfo info;
  const nlohmann::json j = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_array() || j.empty() || !j[0].is_object()) return info;
  const nlohmann::json& link = j[0];
  info.exists = true;
  if (const nlohmann::json* flags = member(link, "flags"); flags != nullptr && flags->is_array()) {
    for (const nlohmann::json& f : *flags) info.up = info.up || text_of(&f) == "UP";
  }
  const nlohmann::json* li = member(link, "linkinfo");
  if (li == nullptr) return info;
  info.kind = text_of(member(*li, "info_kind"));
  const nlohmann::json* data = member(*li, "info_data");
  if (data == nullptr) return info;
  info.state = text_of(member(*data, "state"));
  info.restart_ms = number_of(member(*data, "restart_ms"));
  if (const nlohmann::json* bt = member(*data, "bittiming"); bt != nullptr) {
    info.bitrate = number_of(member(*bt, "bitrate"));
  }
  return info;
}

}  // namespace robotenis::tools
