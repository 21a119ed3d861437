// The first rule an options struct breaks, for its IsValid, internal to the
// library. Every IsValid(std::string* error, std::string* field) of the
// library's options reports the same way:
//  - *field: the path of the field below the struct, JSON-pointer-like
//    ("population", "local/max_evaluations", "torque_limit/1",
//    "scenarios/0/sensor/noise_std/1" for a Study), with the study file's
//    key where one exists;
//  - *error: "<field>: <rule>" (the rule alone where it starts with the
//    field, "rtol must be ..."), the rule in the words a study reader uses at
//    that field's pointer; a rule about the field's own value ends
//    ", got <value>" with the value as the struct holds it.
// A struct that holds others calls their IsValid through Nested, which puts
// its own path in front of theirs.
#pragma once

#include <string>
#include <vector>

namespace scaratune {

// A number as messages show it (the JSON text of a double: "0.5", "-1.0", "1e-06").
std::string ShownNumber(double value);
// A string as messages show it (its JSON text, quoted).
std::string ShownString(const std::string& value);

// "a/b" from "a" and "b"; either may be "".
std::string JoinPath(const std::string& prefix, const std::string& field);

// "<field>: <rule>", or `rule` where it starts with `field` and a space (or `field` is "").
std::string OptionsMessage(const std::string& field, const std::string& rule);
// The rule of an IsValid message (OptionsMessage's `rule`).
std::string OptionsRule(const std::string& error, const std::string& field);

class OptionsCheck {
 public:
  // Either may be null (IsValid's callers may ask for neither).
  OptionsCheck(std::string* error, std::string* field) : error_(error), field_(field) {}

  // Records the fault; returns false, so that `return check.Fail(...)` ends an IsValid.
  bool Fail(const std::string& field, const std::string& rule) const;
  // The rule about the field's own value: "<rule>, got <value>".
  bool Fail(const std::string& field, const std::string& rule, double value) const {
    return Fail(field, rule + ", got " + ShownNumber(value));
  }
  bool FailInteger(const std::string& field, const std::string& rule, long long value) const {
    return Fail(field, rule + ", got " + std::to_string(value));
  }
  // The readers' "expected <what>, got <value>".
  bool Expected(const std::string& field, const std::string& what, double value) const {
    return Fail(field, "expected " + what, value);
  }
  bool ExpectedInteger(const std::string& field, long long lo, long long hi, long long value) const {
    return FailInteger(field, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", value);
  }
  bool ExpectedString(const std::string& field, const std::string& what, const std::string& value) const {
    return Fail(field, "expected " + what + ", got " + ShownString(value));
  }

  // `options.IsValid` with its field under `prefix` ("local", "scenarios/0"; "" for
  // a struct whose fields the study file keeps in the holder's own block).
  template <typename Options>
  bool Nested(const std::string& prefix, const Options& options) const {
    std::string error, field;
    if (options.IsValid(&error, &field)) return true;
    return Fail(JoinPath(prefix, field), OptionsRule(error, field));
  }

  // A parameter list at `field`: non-empty ("expected a non-empty array of <what>"),
  // each entry valid (Nested at "<field>/<i>") and no `path` listed twice (the
  // tuning and uncertainty blocks' parameters).
  template <typename Parameter>
  bool ParameterList(const std::string& field, const std::vector<Parameter>& parameters, const std::string& what) const {
    if (parameters.empty()) return Fail(field, "expected a non-empty array of " + what);
    for (std::size_t i = 0; i < parameters.size(); ++i) {
      const std::string at = field + "/" + std::to_string(i);
      if (!Nested(at, parameters[i])) return false;
      for (std::size_t k = 0; k < i; ++k) {
        if (parameters[k].path == parameters[i].path) {
          return Fail(at + "/path", "parameter \"" + parameters[i].path + "\" is listed twice");
        }
      }
    }
    return true;
  }

 private:
  std::string* error_;
  std::string* field_;
};

}  // namespace scaratune
