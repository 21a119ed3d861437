#include <set>

#include "scaratune/study/distributions.h"
#include "study/spec_blocks.h"

namespace scaratune {

using nlohmann::json;

namespace {

// The nominal value at `path`: the resolved document's, or for a field of a
// scenario's plant that the scenario does not override, the study plant's.
const json* Nominal(const json& resolved, const json& plants, const json::json_pointer& ptr) {
  try {
    if (resolved.contains(ptr)) return &resolved.at(ptr);
    if (plants.contains(ptr)) return &plants.at(ptr);
  } catch (const json::exception&) {
    // An array index beyond the range of std::size_t.
  }
  return nullptr;
}

UncertainParameter ReadParameter(const JsonReader& r, const json& j, const std::string& p, const json& resolved,
                                 const json& plants) {
  if (!j.is_object()) r.Expected(p, j, "an object");
  if (!JsonReader::Has(j, "distribution")) {
    r.Fail(p + "/distribution", "missing; expected \"uniform\", \"normal\" or \"lognormal\"");
  }
  UncertainParameter u;
  u.distribution = r.Choice<Distribution>(j["distribution"], p + "/distribution", "\"uniform\", \"normal\", \"lognormal\"");
  const char* first = "min";
  const char* second = "max";
  if (u.distribution == Distribution::kNormal) first = "mean", second = "std";
  if (u.distribution == Distribution::kLognormal) first = "mu", second = "sigma";
  r.CheckObject(j, p, {"path", "distribution", first, second, "lower", "upper"});

  if (!JsonReader::Has(j, "path")) r.Fail(p + "/path", "missing; expected a JSON pointer such as \"/plant/inertia_scale\"");
  u.path = r.String(j["path"], p + "/path");
  json::json_pointer ptr;
  try {
    ptr = json::json_pointer(u.path);
  } catch (const json::exception&) {
    r.Expected(p + "/path", j["path"], "a JSON pointer (RFC 6901) such as \"/plant/inertia_scale\"");
  }
  const std::string top = u.path.empty() ? std::string() : u.path.substr(1, u.path.find('/', 1) - 1);
  if (top == "controllers") {
    r.Fail(p + "/path", "\"" + u.path + "\" points into the controllers: gains cannot be uncertain (they are what is tuned)");
  }
  const json* target = (top == "plant" || top == "scenarios") ? Nominal(resolved, plants, ptr) : nullptr;
  if (target == nullptr || !target->is_number()) {
    r.Expected(p + "/path", j["path"], "a pointer to a numeric plant, scenario or sensor field of the study");
  }
  const std::string last = u.path.substr(u.path.find_last_of('/') + 1);
  if (last == "joint" || last == "delay" || last == "seed") {
    r.Fail(p + "/path", "\"" + u.path + "\" is an integer field; only real-valued fields can be uncertain");
  }
  u.nominal = target->get<double>();

  if (!JsonReader::Has(j, first)) r.Fail(p + "/" + first, std::string("missing; the ") + ToString(u.distribution) +
                                                          " distribution needs \"" + first + "\" and \"" + second + "\"");
  if (!JsonReader::Has(j, second)) r.Fail(p + "/" + second, std::string("missing; the ") + ToString(u.distribution) +
                                                            " distribution needs \"" + first + "\" and \"" + second + "\"");
  u.a = r.Number(j[first], p + "/" + first);
  if (u.distribution == Distribution::kUniform) {
    u.b = r.Number(j[second], p + "/" + second);
    if (!(u.b > u.a)) r.Fail(p + "/max", "max " + Shown(u.b) + " must exceed min " + Shown(u.a));
  } else {
    u.b = r.Number(j[second], p + "/" + second);
    if (u.b < 0.0) r.Expected(p + "/" + second, j[second], "a standard deviation >= 0");
  }
  if (JsonReader::Has(j, "lower")) u.lower = r.Number(j["lower"], p + "/lower");
  if (JsonReader::Has(j, "upper")) u.upper = r.Number(j["upper"], p + "/upper");
  if (u.lower && u.upper && !(*u.upper > *u.lower)) {
    r.Fail(p + "/upper", "upper " + Shown(*u.upper) + " must exceed lower " + Shown(*u.lower) + " (empty truncation)");
  }
  if (!(TruncationMass(u) > 0.0)) {
    r.Fail(p + (u.lower ? "/lower" : "/upper"), "the truncation interval holds no probability of the distribution");
  }
  return u;
}

}  // namespace

void ReadUncertainty(const JsonReader& r, const json& j, const std::string& p, Study* study) {
  r.CheckObject(j, p, {"samples", "sampling", "seed", "parameters"});
  UncertaintyOptions u;
  if (JsonReader::Has(j, "samples")) u.samples = r.Integer(j["samples"], p + "/samples", 1, 1000000L);
  if (JsonReader::Has(j, "sampling")) u.sampling = r.Choice<Sampling>(j["sampling"], p + "/sampling", "\"lhs\", \"random\", \"sobol\"");
  if (JsonReader::Has(j, "seed")) u.seed = static_cast<std::uint64_t>(r.Integer(j["seed"], p + "/seed", 0, 4294967295L));
  if (!JsonReader::Has(j, "parameters") || !j["parameters"].is_array() || j["parameters"].empty()) {
    r.Expected(p + "/parameters", j.value("parameters", json()), "a non-empty array of uncertain parameters");
  }
  const json resolved = ResolvedJson(*study);
  json plants = json::object();
  for (std::size_t i = 0; i < study->scenarios.size(); ++i) plants["scenarios"][i]["plant"] = PlantJson(study->scenarios[i].plant);
  std::set<std::string> paths;
  const json& list = j["parameters"];
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string pp = p + "/parameters/" + std::to_string(i);
    u.parameters.push_back(ReadParameter(r, list[i], pp, resolved, plants));
    if (!paths.insert(u.parameters.back().path).second) {
      r.Fail(pp + "/path", "parameter \"" + u.parameters.back().path + "\" is listed twice");
    }
  }
  if (u.sampling == Sampling::kSobol && u.parameters.size() > kSobolMaxDimensions) {
    r.Fail(p + "/parameters", "sobol sampling takes at most " + std::to_string(kSobolMaxDimensions) + " parameters, got " +
                                  std::to_string(u.parameters.size()));
  }
  study->uncertainty = u;
}

json UncertaintyJson(const UncertaintyOptions& u) {
  json params = json::array();
  for (const UncertainParameter& p : u.parameters) {
    json pj = {{"path", p.path}, {"distribution", ToString(p.distribution)}};
    if (p.distribution == Distribution::kUniform) {
      pj["min"] = p.a;
      pj["max"] = p.b;
    } else if (p.distribution == Distribution::kNormal) {
      pj["mean"] = p.a;
      pj["std"] = p.b;
    } else {
      pj["mu"] = p.a;
      pj["sigma"] = p.b;
    }
    if (p.lower) pj["lower"] = *p.lower;
    if (p.upper) pj["upper"] = *p.upper;
    params.push_back(pj);
  }
  return json{{"samples", u.samples}, {"sampling", ToString(u.sampling)}, {"seed", u.seed}, {"parameters", params}};
}

json ToJson(const UncertaintyOptions& u) { return UncertaintyJson(u); }

}  // namespace scaratune
