#include "pipeline/option_value.h"

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::pipeline {

nlohmann::json to_json(const OptionValue& value) {
  return std::visit(
      [](const auto& v) -> nlohmann::json {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::monostate>)
          return nullptr;
        else
          return v;
      },
      value);
}

std::string to_text(const OptionValue& value) {
  if (std::holds_alternative<std::monostate>(value)) return "~";
  if (const auto* s = std::get_if<std::string>(&value)) return *s;
  return to_json(value).dump();
}

std::string SourceLocation::text() const {
  if (line > 0) return fmt::format("{}:{}", file, line);
  return file;
}

void ResolvedOptions::set(const std::string& key, OptionValue value) {
  for (auto& [k, v] : entries_) {
    if (k == key) {
      v = std::move(value);
      return;
    }
  }
  entries_.emplace_back(key, std::move(value));
}

bool ResolvedOptions::has(const std::string& key) const {
  for (const auto& [k, v] : entries_)
    if (k == key) return !std::holds_alternative<std::monostate>(v);
  return false;
}

const OptionValue& ResolvedOptions::get(const std::string& key) const {
  for (const auto& [k, v] : entries_)
    if (k == key) return v;
  // A stage asking for a key its own schema lacks is a programming error, not a user error.
  throw Error("internal: option '" + key + "' is not in the stage's schema");
}

glm::dvec3 ResolvedOptions::triplet(const std::string& key) const {
  const auto& v = std::get<std::vector<double>>(get(key));
  return {v.at(0), v.at(1), v.at(2)};
}

nlohmann::json ResolvedOptions::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : entries_) j[k] = pipeline::to_json(v);
  return j;
}

}  // namespace ivorybill::pipeline
