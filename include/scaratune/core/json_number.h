// A double in the output JSON: the number, or null where it is not finite
// (JSON has no NaN or infinity, and the results never carry one).
#pragma once

#include <cmath>
#include <optional>

#include <nlohmann/json.hpp>

namespace scaratune {

inline nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
// An absent value is null too.
inline nlohmann::json NumberOrNull(const std::optional<double>& v) { return v ? NumberOrNull(*v) : nlohmann::json(nullptr); }

}  // namespace scaratune
