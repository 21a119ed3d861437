// The "identification" block (identification_options.h): reader, rules and
// the resolved form.
#include <cmath>
#include <set>

#include "scaratune/core/files.h"
#include "scaratune/model/regressor.h"
#include "scaratune/model/urdf.h"
#include "study/spec_blocks.h"

namespace scaratune {

using nlohmann::json;

const char* ToString(IdentificationMethod method) {
  return method == IdentificationMethod::kInverseDynamics ? "inverse_dynamics" : "output_error";
}

bool FromString(const std::string& text, IdentificationMethod* method) {
  if (text == "inverse_dynamics") {
    *method = IdentificationMethod::kInverseDynamics;
  } else if (text == "output_error") {
    *method = IdentificationMethod::kOutputError;
  } else {
    return false;
  }
  return true;
}

bool IdentificationOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (data.empty()) return check.Fail("data", "expected the path of the log CSV, relative to the study file");
  if (robot.empty()) return check.Fail("robot", "expected the path of the robot's URDF, relative to the study file");
  if (method == IdentificationMethod::kOutputError) {
    return check.Fail("method", "\"output_error\" is not yet implemented; use \"inverse_dynamics\"");
  }
  if (!(cutoff_hz > 0.0) || !std::isfinite(cutoff_hz)) {
    return check.Expected("filter/cutoff_hz", "a positive cut-off frequency in Hz", cutoff_hz);
  }
  if (order < 1 || order > 8) return check.ExpectedInteger("filter/order", 1, 8, order);
  for (std::size_t j = 0; j < sigma.size(); ++j) {
    if (!(sigma[j] > 0.0) || !std::isfinite(sigma[j])) {
      return check.Expected("noise/" + std::to_string(j), "a positive torque noise σ", sigma[j]);
    }
  }
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(gravity[static_cast<std::size_t>(k)])) {
      return check.Expected("gravity/" + std::to_string(k), "a finite number", gravity[static_cast<std::size_t>(k)]);
    }
  }
  return true;
}

namespace {

// "a, b, c".
std::string JoinNames(const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& name : names) list += (list.empty() ? "" : ", ") + name;
  return list;
}

// The unknowns' entries expanded to standard parameter names, in column order.
std::vector<std::string> ExpandUnknowns(const JsonReader& r, const json& j, const std::string& p, const Chain& chain) {
  const std::vector<std::string> names = StandardParameterNames(chain, RegressorOptions{});
  if (j.is_string() && j.get<std::string>() == "all") return names;
  if (!j.is_array() || j.empty()) r.Expected(p, j, "\"all\" or a non-empty array of parameter, link or joint names");
  std::set<std::string> chosen;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string at = p + "/" + std::to_string(i);
    const std::string entry = r.String(j[i], at);
    const std::size_t before = chosen.size();
    bool known = false;
    for (const std::string& name : names) {
      // "<link>" or "<joint>": every parameter named "<entry>.<...>".
      if (name == entry || (name.size() > entry.size() && name.compare(0, entry.size(), entry) == 0 &&
                            name[entry.size()] == '.')) {
        known = true;
        chosen.insert(name);
      }
    }
    if (!known) {
      r.Fail(at, "no parameter, link or joint \"" + entry + "\" in " + chain.name +
                     "; expected \"<link>.m\" (mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz), \"<joint>.Fv\" or "
                     "\"<joint>.Fc\", a link or a joint name; links: " +
                     JoinNames(chain.LinkNames()) + "; joints: " + JoinNames(chain.JointNames()));
    }
    if (chosen.size() == before) r.Fail(at, "\"" + entry + "\" repeats parameters listed before it");
  }
  std::vector<std::string> out;
  for (const std::string& name : names) {
    if (chosen.count(name)) out.push_back(name);
  }
  return out;
}

}  // namespace

void ReadIdentification(const JsonReader& r, const json& j, const std::string& p, const std::string& study_file,
                        const UrdfRobot* plant_robot, IdentificationOptions* o) {
  r.CheckObject(j, p, {"data", "robot", "unknowns", "method", "filter", "noise", "gravity"});
  if (!JsonReader::Has(j, "data")) r.Fail(p + "/data", "missing; expected the log CSV, relative to the study file");
  o->data = r.String(j["data"], p + "/data");
  if (JsonReader::Has(j, "robot")) {
    o->robot = r.String(j["robot"], p + "/robot");
  } else if (plant_robot) {  // the plant's URDF (its file, without the study's payload or links), and its gravity
    o->robot = plant_robot->file;
    for (int i = 0; i < 3; ++i) o->gravity[static_cast<std::size_t>(i)] = plant_robot->gravity(i);
  } else {
    r.Fail(p + "/robot", "missing; expected the robot's URDF, relative to the study file (or a plant with a \"robot\")");
  }
  o->data_path = PathBeside(study_file, o->data);
  o->robot_path = PathBeside(study_file, o->robot);
  if (JsonReader::Has(j, "method")) {
    o->method = r.Choice<IdentificationMethod>(j["method"], p + "/method", "\"inverse_dynamics\", \"output_error\"");
  }
  if (JsonReader::Has(j, "filter")) {
    const json& f = j["filter"];
    r.CheckObject(f, p + "/filter", {"cutoff_hz", "order"});
    if (JsonReader::Has(f, "cutoff_hz")) o->cutoff_hz = r.Number(f["cutoff_hz"], p + "/filter/cutoff_hz");
    if (JsonReader::Has(f, "order")) o->order = static_cast<int>(r.Integer(f["order"], p + "/filter/order", 1, 8));
  }
  if (JsonReader::Has(j, "gravity")) {
    o->gravity = r.Array<3>(j["gravity"], p + "/gravity", [&](const json& v, const std::string& q) { return r.Number(v, q); });
  }
  const json noise = JsonReader::Has(j, "noise") ? j["noise"] : json("estimated");
  if (noise.is_number()) {
    o->sigma = {r.Number(noise, p + "/noise")};
  } else if (noise.is_array()) {
    for (std::size_t i = 0; i < noise.size(); ++i) o->sigma.push_back(r.Number(noise[i], p + "/noise/" + std::to_string(i)));
  } else if (!(noise.is_string() && noise.get<std::string>() == "estimated")) {
    r.Expected(p + "/noise", noise, "\"estimated\", a torque noise σ for every joint, or an array of one per joint");
  }
  CheckOptions(r, *o, j, p);
  // The robot: its names for the unknowns, its joint count for σ.
  Chain chain;
  try {
    chain = ReadUrdfChain(o->robot_path);
  } catch (const RobotError& e) {
    r.Fail(p + "/robot", e.what());
  }
  o->unknowns = ExpandUnknowns(r, JsonReader::Has(j, "unknowns") ? j["unknowns"] : json("all"), p + "/unknowns", chain);
  if (noise.is_number()) o->sigma.assign(static_cast<std::size_t>(chain.dof()), o->sigma[0]);
  if (!o->sigma.empty() && o->sigma.size() != static_cast<std::size_t>(chain.dof())) {
    r.Fail(p + "/noise", "expected " + std::to_string(chain.dof()) + " numbers, one per joint of " + o->robot + ", got " +
                             std::to_string(o->sigma.size()));
  }
}

json IdentificationJson(const IdentificationOptions& o) {
  json j = {{"data", o.data},
            {"robot", o.robot},
            {"unknowns", o.unknowns},
            {"method", ToString(o.method)},
            {"filter", {{"cutoff_hz", o.cutoff_hz}, {"order", o.order}}},
            {"gravity", o.gravity}};
  j["noise"] = o.sigma.empty() ? json("estimated") : json(o.sigma);
  return j;
}

}  // namespace scaratune
