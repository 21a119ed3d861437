#include "core/options_check.h"

#include <cmath>

#include <nlohmann/json.hpp>

namespace scaratune {

// JSON writes a non-finite double as null; a message says what it is.
std::string ShownNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return nlohmann::json(value).dump();
}

std::string ShownString(const std::string& value) {
  std::string s = nlohmann::json(value).dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";  // as Shown (json_reader.h)
  return s;
}

std::string JoinPath(const std::string& prefix, const std::string& field) {
  if (prefix.empty()) return field;
  if (field.empty()) return prefix;
  return prefix + "/" + field;
}

std::string OptionsMessage(const std::string& field, const std::string& rule) {
  if (field.empty()) return rule;
  if (rule.size() > field.size() && rule.compare(0, field.size(), field) == 0 && rule[field.size()] == ' ') return rule;
  return field + ": " + rule;
}

std::string OptionsRule(const std::string& error, const std::string& field) {
  if (field.empty()) return error;
  const std::string prefix = field + ": ";
  return error.compare(0, prefix.size(), prefix) == 0 ? error.substr(prefix.size()) : error;
}

bool OptionsCheck::Fail(const std::string& field, const std::string& rule) const {
  if (error_) *error_ = OptionsMessage(field, rule);
  if (field_) *field_ = field;
  return false;
}

}  // namespace scaratune
