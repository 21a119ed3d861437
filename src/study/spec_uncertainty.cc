#include "scaratune/study/distributions.h"
#include "study/spec_blocks.h"

namespace scaratune {

using nlohmann::json;

namespace {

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
  CheckRules(r, [&](const OptionsCheck& c) { return UncertainPathRules(u, resolved, plants, c); }, j, p);
  u.nominal = UncertainTarget(resolved, plants, u.path)->get<double>();

  if (!JsonReader::Has(j, first)) r.Fail(p + "/" + first, std::string("missing; the ") + ToString(u.distribution) +
                                                          " distribution needs \"" + first + "\" and \"" + second + "\"");
  if (!JsonReader::Has(j, second)) r.Fail(p + "/" + second, std::string("missing; the ") + ToString(u.distribution) +
                                                            " distribution needs \"" + first + "\" and \"" + second + "\"");
  // Numbers here; their rules are UncertainParameter::IsValid's.
  u.a = r.Number(j[first], p + "/" + first);
  u.b = r.Number(j[second], p + "/" + second);
  if (JsonReader::Has(j, "lower")) u.lower = r.Number(j["lower"], p + "/lower");
  if (JsonReader::Has(j, "upper")) u.upper = r.Number(j["upper"], p + "/upper");
  CheckOptions(r, u, j, p);
  return u;
}

}  // namespace

void ReadUncertainty(const JsonReader& r, const json& j, const std::string& p, Study* study) {
  r.CheckObject(j, p, {"samples", "sampling", "seed", "parameters"});
  UncertaintyOptions u;
  if (JsonReader::Has(j, "samples")) u.samples = r.Integer(j["samples"], p + "/samples", kUncertaintySamplesRange);
  if (JsonReader::Has(j, "sampling")) u.sampling = r.Choice<Sampling>(j["sampling"], p + "/sampling", "\"lhs\", \"random\", \"sobol\"");
  if (JsonReader::Has(j, "seed")) u.seed = static_cast<std::uint64_t>(r.Integer(j["seed"], p + "/seed", kSeedRange));
  if (!JsonReader::Has(j, "parameters") || !j["parameters"].is_array() || j["parameters"].empty()) {
    r.Expected(p + "/parameters", j.value("parameters", json()), "a non-empty array of uncertain parameters");
  }
  const json resolved = ResolvedJson(*study);
  const json plants = ScenarioPlants(*study);
  const json& list = j["parameters"];
  for (std::size_t i = 0; i < list.size(); ++i) {
    u.parameters.push_back(ReadParameter(r, list[i], p + "/parameters/" + std::to_string(i), resolved, plants));
  }
  CheckOptions(r, u, j, p);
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
