#include "scaratune/study/spec.h"

#include "core/json_reader.h"
#include "scaratune/core/files.h"
#include "scaratune/core/json_number.h"
#include "study/spec_blocks.h"
#include "study/spec_optimizer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

namespace scaratune {

using nlohmann::json;

void ReportRule(const JsonReader& r, const std::string& error, const std::string& field, const json& j,
                const std::string& p) {
  std::string rule = OptionsRule(error, field);
  if (field.empty()) r.Fail(p, rule);
  // The field's pointer, cut where the block holds a number or a string
  // ("torque_limit/1" of "torque_limit": 0, a pair given as one number).
  std::string at;
  for (std::size_t begin = 0; begin <= field.size();) {
    const std::size_t end = std::min(field.find('/', begin), field.size());
    if (!at.empty() && j.is_structured() && j.contains(json::json_pointer(at)) && j.at(json::json_pointer(at)).is_primitive() &&
        !j.at(json::json_pointer(at)).is_null()) {
      break;
    }
    at += "/" + field.substr(begin, end - begin);
    begin = end + 1;
  }
  const json::json_pointer pointer(at);
  if (j.is_structured() && j.contains(pointer)) {
    // The value as the options hold it: a double's text, or an integer field's ("5" of 5.0).
    const json& v = j.at(pointer);
    std::vector<std::string> held;
    if (v.is_string()) held.push_back(Shown(v));
    if (v.is_number()) {
      const double d = v.get<double>();
      held.push_back(ShownNumber(d));
      if (std::floor(d) == d && std::fabs(d) < 9.2e18) held.push_back(std::to_string(static_cast<long long>(d)));
    }
    for (const std::string& h : held) {
      const std::string suffix = ", got " + h;
      if (rule.size() >= suffix.size() && rule.compare(rule.size() - suffix.size(), suffix.size(), suffix) == 0) {
        rule = rule.substr(0, rule.size() - suffix.size()) + ", got " + Shown(v);
        break;
      }
    }
  }
  r.Fail(p + at, rule);
}

namespace {

void ReadPlant(const JsonReader& r, const json& j, const std::string& p, PlantOptions* plant) {
  r.CheckObject(j, p, {"model", "robot", "gravity", "tip", "payload", "links", "inertia_scale", "viscous_friction",
                       "coulomb_friction", "coulomb_velocity"});
  if (JsonReader::Has(j, "model") && JsonReader::Has(j, "robot")) {
    r.Fail(p + "/robot", "\"robot\" and \"model\" exclude each other: the plant is a URDF robot or a hand-coded model");
  }
  if (JsonReader::Has(j, "model")) {
    plant->model = r.Choice<ModelType>(j["model"], p + "/model", "\"paper\", \"consistent\"");
    plant->robot.reset();
  }
  if (HasRobotFields(j)) plant->robot = ReadRobot(r, j, p, plant->robot.get());
  if (JsonReader::Has(j, "inertia_scale")) plant->inertia_scale = r.Number(j["inertia_scale"], p + "/inertia_scale");
  if (JsonReader::Has(j, "viscous_friction"))
    plant->viscous_friction = NumberPair(r, j["viscous_friction"], p + "/viscous_friction");
  if (JsonReader::Has(j, "coulomb_friction"))
    plant->coulomb_friction = NumberPair(r, j["coulomb_friction"], p + "/coulomb_friction");
  if (JsonReader::Has(j, "coulomb_velocity"))
    plant->coulomb_velocity = r.Number(j["coulomb_velocity"], p + "/coulomb_velocity");
  CheckOptions(r, *plant, j, p);
}

void ReadSimulation(const JsonReader& r, const json& j, const std::string& p, SimulationOptions* sim) {
  r.CheckObject(j, p, {"duration", "output_step", "rtol", "atol", "integrator", "step", "max_steps"});
  // Numbers here; their rules are SimulationOptions::IsValid's and the study's limits (study_rules.h).
  if (JsonReader::Has(j, "duration")) sim->duration = r.Number(j["duration"], p + "/duration");
  if (JsonReader::Has(j, "output_step")) sim->output_step = r.Number(j["output_step"], p + "/output_step");
  IntegratorOptions& in = sim->integrator;
  if (JsonReader::Has(j, "rtol")) in.rtol = r.Number(j["rtol"], p + "/rtol");
  if (JsonReader::Has(j, "atol")) in.atol = r.Number(j["atol"], p + "/atol");
  if (JsonReader::Has(j, "integrator"))
    in.type = r.Choice<IntegratorType>(j["integrator"], p + "/integrator", "\"adaptive\", \"rk4\"");
  if (JsonReader::Has(j, "step")) {
    if (in.type != IntegratorType::kRk4) r.Fail(p + "/step", "a fixed step applies only to \"integrator\": \"rk4\"");
    in.rk4_step = r.Number(j["step"], p + "/step");
  } else if (in.type == IntegratorType::kRk4) {
    r.Fail(p + "/step", "\"integrator\": \"rk4\" needs a fixed \"step\" in seconds");
  }
  // Any integer a double holds exactly; the range is IntegratorOptions::IsValid's.
  constexpr long kExact = 1L << 53;
  if (JsonReader::Has(j, "max_steps")) in.max_steps = r.Integer(j["max_steps"], p + "/max_steps", -kExact, kExact);
  CheckOptions(r, *sim, j, p);
  CheckRules(r, [&](const OptionsCheck& c) { return SimulationLimitRules(*sim, c); }, j, p);
  if (in.type == IntegratorType::kRk4) {
    in.max_steps = std::max<long>(in.max_steps, static_cast<long>(std::ceil(sim->duration / in.rk4_step)) + 16);
  }
}

void ReadMetrics(const JsonReader& r, const json& j, const std::string& p, MetricsOptions* m) {
  r.CheckObject(j, p, {"settling_band", "disturbance_band", "torque_reversal_band"});
  if (JsonReader::Has(j, "settling_band")) m->settling_band = r.Number(j["settling_band"], p + "/settling_band");
  if (JsonReader::Has(j, "disturbance_band")) m->disturbance_band = r.Number(j["disturbance_band"], p + "/disturbance_band");
  if (JsonReader::Has(j, "torque_reversal_band")) {
    m->torque_reversal_band = r.Number(j["torque_reversal_band"], p + "/torque_reversal_band");
  }
  CheckOptions(r, *m, j, p);
}

void ReadReference(const JsonReader& r, const json& j, const std::string& p, ReferenceOptions* ref) {
  if (!j.is_object()) r.Expected(p, j, "an object");
  if (!JsonReader::Has(j, "type")) r.Fail(p + "/type", "missing; expected \"step\" or \"cosine\"");
  ref->type = r.Choice<ReferenceType>(j["type"], p + "/type", "\"step\", \"cosine\"");
  const auto number = [&](const json& v, const std::string& q) { return r.Number(v, q); };
  if (ref->type == ReferenceType::kStep) {
    r.CheckObject(j, p, {"type", "target"});
    if (JsonReader::Has(j, "target")) ref->target = r.Array<2>(j["target"], p + "/target", number);
  } else {
    r.CheckObject(j, p, {"type", "offset", "amplitude", "omega"});
    if (JsonReader::Has(j, "offset")) ref->offset = r.Array<2>(j["offset"], p + "/offset", number);
    if (JsonReader::Has(j, "amplitude")) ref->amplitude = r.Array<2>(j["amplitude"], p + "/amplitude", number);
    if (JsonReader::Has(j, "omega")) ref->omega = r.Number(j["omega"], p + "/omega");
  }
  CheckOptions(r, *ref, j, p);
}

void ReadScenario(const JsonReader& r, const json& j, const std::string& p, const Study& study, ScenarioOptions* s) {
  r.CheckObject(j, p, {"name", "reference", "initial_state", "disturbances", "torque_limit", "sample_time", "sensor",
                       "plant"});
  if (!JsonReader::Has(j, "name")) r.Fail(p + "/name", "missing; every scenario needs a name");
  s->name = r.Name(j["name"], p + "/name");
  if (!JsonReader::Has(j, "reference")) r.Fail(p + "/reference", "missing; expected an object with a \"type\"");
  ReadReference(r, j["reference"], p + "/reference", &s->reference);
  if (JsonReader::Has(j, "initial_state")) {
    s->initial_state =
        r.Array<4>(j["initial_state"], p + "/initial_state", [&](const json& v, const std::string& q) { return r.Number(v, q); });
  }
  if (JsonReader::Has(j, "disturbances")) {
    const json& list = j["disturbances"];
    const std::string lp = p + "/disturbances";
    if (!list.is_array()) r.Expected(lp, list, "an array of disturbances");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const json& d = list[i];
      const std::string dp = lp + "/" + std::to_string(i);
      r.CheckObject(d, dp, {"joint", "start", "end", "torque"});
      Disturbance dist;
      if (!JsonReader::Has(d, "joint")) r.Fail(dp + "/joint", "missing; expected 1 or 2");
      dist.joint = static_cast<int>(r.Integer(d["joint"], dp + "/joint", 1, 2)) - 1;
      if (!JsonReader::Has(d, "start")) r.Fail(dp + "/start", "missing; expected a start time in seconds");
      dist.start = r.Number(d["start"], dp + "/start");
      if (JsonReader::Has(d, "end")) dist.end = r.Number(d["end"], dp + "/end");
      if (!JsonReader::Has(d, "torque")) r.Fail(dp + "/torque", "missing; expected a torque in N·m");
      dist.torque = r.Number(d["torque"], dp + "/torque");
      CheckOptions(r, dist, d, dp);
      s->disturbances.push_back(dist);
    }
  }
  if (JsonReader::Has(j, "torque_limit")) {
    const json& t = j["torque_limit"];
    const std::string tp = p + "/torque_limit";
    if (!t.is_array() && !t.is_number()) r.Expected(tp, t, "null, a positive number or an array of 2 positive numbers");
    s->actuator.torque_limit = NumberPair(r, t, tp);
  }
  if (JsonReader::Has(j, "sample_time")) s->actuator.sample_time = r.Number(j["sample_time"], p + "/sample_time");
  CheckOptions(r, s->actuator, j, p);
  if (JsonReader::Has(j, "sensor")) {
    s->sensor.emplace();
    ReadSensor(r, j["sensor"], p + "/sensor", &*s->sensor);
  }
  s->plant = study.plant;
  if (JsonReader::Has(j, "plant")) ReadPlant(r, j["plant"], p + "/plant", &s->plant);
  CheckOptions(r, *s, j, p);
  CheckRules(r, [&](const OptionsCheck& c) { return ScenarioRules(*s, study.scenarios, study.scenarios.size(), study.simulation, c); },
             j, p);
}

void ReadBackstepping(const JsonReader& r, const json& j, const std::string& p, BacksteppingGains<double>* g) {
  r.CheckObject(j, p, {"k1", "k2"});
  if (JsonReader::Has(j, "k1")) {
    const auto v = r.Pair(j["k1"], p + "/k1", true);
    g->k1 << v[0], v[1];
  }
  if (JsonReader::Has(j, "k2")) {
    const auto v = r.Pair(j["k2"], p + "/k2", true);
    g->k2 << v[0], v[1];
  }
}

void ReadPch(const JsonReader& r, const json& j, const std::string& p, PchGains<double>* g) {
  r.CheckObject(j, p, {"KP", "KD", "a"});
  if (JsonReader::Has(j, "KP")) {
    const auto v = r.Pair(j["KP"], p + "/KP", true);
    g->KP << v[0], v[1];
  }
  if (JsonReader::Has(j, "KD")) {
    const auto v = r.Pair(j["KD"], p + "/KD", false);
    g->KD << v[0], v[1];
  }
  if (JsonReader::Has(j, "a")) {
    const auto v = r.Array<3>(j["a"], p + "/a", [&](const json& x, const std::string& q) { return r.Number(x, q); });
    g->a << v[0], v[1], v[2];
  }
  if (!IsMdPositiveDefinite(*g)) {
    std::ostringstream msg;
    msg << "Md = [[a1, a2], [a2, a3]] = [[" << g->a(0) << ", " << g->a(1) << "], [" << g->a(1) << ", " << g->a(2)
        << "]] is not positive definite (need a1 > 0 and a1*a3 - a2^2 > 0)";
    r.Fail(p + "/a", msg.str());
  }
}

void ReadController(const JsonReader& r, const json& j, const std::string& p, ControllerSpec* c) {
  if (!j.is_object()) r.Expected(p, j, "an object");
  if (!JsonReader::Has(j, "type")) r.Fail(p + "/type", "missing; expected \"backstepping\", \"pch\" or \"hybrid\"");
  ControllerParams<double>& cp = c->params;
  cp.type = r.Choice<ControllerType>(j["type"], p + "/type", "\"backstepping\", \"pch\", \"hybrid\"");
  switch (cp.type) {
    case ControllerType::kBackstepping: {
      r.CheckObject(j, p, {"name", "type", "k1", "k2"});
      json gains = json::object();
      for (const char* k : {"k1", "k2"}) {
        if (j.contains(k)) gains[k] = j[k];
      }
      ReadBackstepping(r, gains, p, &cp.backstepping);
      break;
    }
    case ControllerType::kPch: {
      r.CheckObject(j, p, {"name", "type", "KP", "KD", "a"});
      json gains = json::object();
      for (const char* k : {"KP", "KD", "a"}) {
        if (j.contains(k)) gains[k] = j[k];
      }
      ReadPch(r, gains, p, &cp.pch);
      break;
    }
    case ControllerType::kHybrid:
      r.CheckObject(j, p, {"name", "type", "pch", "backstepping", "T_C", "t1", "beta"});
      if (JsonReader::Has(j, "pch")) {
        ReadPch(r, j["pch"], p + "/pch", &cp.pch);
      }
      if (JsonReader::Has(j, "backstepping")) ReadBackstepping(r, j["backstepping"], p + "/backstepping", &cp.backstepping);
      if (JsonReader::Has(j, "T_C")) cp.T_C = r.Positive(j["T_C"], p + "/T_C");
      if (JsonReader::Has(j, "t1")) cp.t1 = r.NonNegative(j["t1"], p + "/t1");
      if (JsonReader::Has(j, "beta")) cp.beta = r.Positive(j["beta"], p + "/beta");
      break;
  }
  c->name = JsonReader::Has(j, "name") ? r.Name(j["name"], p + "/name") : std::string(ToString(cp.type));
}

}  // namespace

json PlantJson(const PlantOptions& p) {
  json j = p.robot ? RobotJson(*p.robot) : json{{"model", ToString(p.model)}};
  j["inertia_scale"] = p.inertia_scale;
  j["viscous_friction"] = p.viscous_friction;
  j["coulomb_friction"] = p.coulomb_friction;
  j["coulomb_velocity"] = p.coulomb_velocity;
  return j;
}

namespace {

void ReadOptimizer(const JsonReader& r, const json& j, const std::string& p, const Study& study,
                   const std::string& pagmo_method, OptimizerOptions* o) {
  if (!j.is_object()) r.Expected(p, j, "an object");
  if (JsonReader::Has(j, "library")) {
    const std::string lib = r.String(j["library"], p + "/library");
    if (lib == "nlopt") {
      o->library = OptimizerLibrary::kNlopt;
    } else if (lib == "ceres") {
      o->library = OptimizerLibrary::kCeres;
    } else if (lib == "pagmo") {
      o->library = OptimizerLibrary::kPagmo;
    } else {
      r.Expected(p + "/library", j["library"], "\"nlopt\", \"ceres\" or \"pagmo\"");
    }
  }
  if (o->library == OptimizerLibrary::kPagmo) {
    ReadPagmoOptimizer(r, j, p, pagmo_method, &o->pagmo);
  } else if (o->library == OptimizerLibrary::kNlopt) {
    r.CheckObject(j, p, {"library", "algorithm", "max_evaluations", "max_time", "xtol_rel", "ftol_rel", "ftol_abs",
                         "seed", "restarts", "local"});
    if (JsonReader::Has(j, "algorithm")) {
      // Whether NLopt has it is the NLopt backend's to say (search/study_check.h).
      o->algorithm = r.String(j["algorithm"], p + "/algorithm");
    }
    if (JsonReader::Has(j, "max_evaluations"))
      o->max_evaluations = r.Integer(j["max_evaluations"], p + "/max_evaluations", kMaxEvaluationsRange);
    // 0 stands for "not given" (OptimizerOptions::IsValid takes it): a key given is positive.
    if (JsonReader::Has(j, "max_time")) o->max_time_s = r.Positive(j["max_time"], p + "/max_time");
    if (JsonReader::Has(j, "xtol_rel")) o->xtol_rel = r.Positive(j["xtol_rel"], p + "/xtol_rel");
    if (JsonReader::Has(j, "ftol_rel")) o->ftol_rel = r.Positive(j["ftol_rel"], p + "/ftol_rel");
    if (JsonReader::Has(j, "ftol_abs")) o->ftol_abs = r.Positive(j["ftol_abs"], p + "/ftol_abs");
    if (JsonReader::Has(j, "seed")) o->seed = static_cast<std::uint64_t>(r.Integer(j["seed"], p + "/seed", kSeedRange));
    if (JsonReader::Has(j, "restarts")) o->restarts = static_cast<int>(r.Integer(j["restarts"], p + "/restarts", kRestartsRange));
    if (JsonReader::Has(j, "local")) {
      const json& l = j["local"];
      const std::string lp = p + "/local";
      r.CheckObject(l, lp, {"algorithm", "max_evaluations"});
      NloptLocalOptions local;
      if (JsonReader::Has(l, "algorithm")) {
        local.algorithm = r.String(l["algorithm"], lp + "/algorithm");
      }
      if (JsonReader::Has(l, "max_evaluations"))
        local.max_evaluations = r.Integer(l["max_evaluations"], lp + "/max_evaluations", kMaxEvaluationsRange);
      o->local = local;
    }
  } else {
    ReadCeresOptimizer(r, j, p, study, o);
  }
  CheckOptions(r, *o, j, p);
}

void ReadPareto(const JsonReader& r, const json& j, const std::string& p, Study* study) {
  r.CheckObject(j, p, {"objectives", "method", "points", "reference_point"});
  ParetoOptions o;
  if (!JsonReader::Has(j, "objectives") || !j["objectives"].is_array() || j["objectives"].size() < 2 ||
      j["objectives"].size() > 3) {
    r.Expected(p + "/objectives", j.value("objectives", json()), "an array of 2 or 3 objective terms");
  }
  for (std::size_t i = 0; i < j["objectives"].size(); ++i) {
    o.objectives.push_back(ReadTerm(r, j["objectives"][i], p + "/objectives/" + std::to_string(i), *study, false));
  }
  if (JsonReader::Has(j, "method")) {
    o.method = r.Choice<ParetoMethod>(j["method"], p + "/method",
                                      "\"epsilon_constraint\", \"weighted_sum\", " + PagmoAlgorithmList(true));
  }
  if (JsonReader::Has(j, "points")) o.points = static_cast<int>(r.Integer(j["points"], p + "/points", kParetoPointsRange));
  if (JsonReader::Has(j, "reference_point")) {
    const json& rp = j["reference_point"];
    if (!rp.is_array() || rp.size() != o.objectives.size()) {
      r.Expected(p + "/reference_point", rp, "an array of " + std::to_string(o.objectives.size()) + " numbers");
    }
    std::vector<double> ref;
    for (std::size_t i = 0; i < rp.size(); ++i) ref.push_back(r.Number(rp[i], p + "/reference_point/" + std::to_string(i)));
    o.reference_point = ref;
  }
  CheckOptions(r, o, j, p);
  CheckRules(r, [&](const OptionsCheck& c) { return ParetoRules(o, *study, c); }, study->source, "");
  study->pareto = o;
}

// Long: the tuning block's fields in document order, each with its pointer; the rules move to
// TuningOptions::IsValid (issue 25 item 4), which shortens it, so it is not split here.
void ReadTuning(const JsonReader& r, const json& j, const std::string& p, Study* study, bool objective_optional,
                const std::string& pagmo_method) {
  r.CheckObject(j, p, {"parameters", "objective", "constraints", "optimizer", "threads", "failure_cost"});
  TuningOptions t;
  const json resolved = ResolvedJson(*study);
  if (!JsonReader::Has(j, "parameters") || !j["parameters"].is_array() || j["parameters"].empty()) {
    r.Expected(p + "/parameters", j.value("parameters", json()), "a non-empty array of parameters");
  }
  for (std::size_t i = 0; i < j["parameters"].size(); ++i) {
    const json& pj = j["parameters"][i];
    const std::string pp = p + "/parameters/" + std::to_string(i);
    r.CheckObject(pj, pp, {"path", "lower", "upper", "scale"});
    ParameterOptions par;
    if (!JsonReader::Has(pj, "path")) r.Fail(pp + "/path", "missing; expected a JSON pointer such as \"/controllers/0/T_C\"");
    par.path = r.String(pj["path"], pp + "/path");
    CheckRules(r, [&](const OptionsCheck& c) { return ParameterPathRules(par, resolved, *study, c); }, pj, pp);
    par.initial = ParameterTarget(resolved, par.path)->get<double>();
    if (!JsonReader::Has(pj, "lower")) r.Fail(pp + "/lower", "missing; expected the lower bound");
    if (!JsonReader::Has(pj, "upper")) r.Fail(pp + "/upper", "missing; expected the upper bound");
    par.lower = r.Number(pj["lower"], pp + "/lower");
    par.upper = r.Number(pj["upper"], pp + "/upper");
    if (JsonReader::Has(pj, "scale")) par.scale = r.Choice<ParameterScale>(pj["scale"], pp + "/scale", "\"linear\", \"log\"");
    CheckOptions(r, par, pj, pp);
    t.parameters.push_back(par);
  }
  if (!(objective_optional && !JsonReader::Has(j, "objective")) &&
      (!JsonReader::Has(j, "objective") || !j["objective"].is_array() || j["objective"].empty())) {
    r.Expected(p + "/objective", j.value("objective", json()), "a non-empty array of objective terms");
  }
  for (std::size_t i = 0; JsonReader::Has(j, "objective") && i < j["objective"].size(); ++i) {
    t.objective.push_back(ReadTerm(r, j["objective"][i], p + "/objective/" + std::to_string(i), *study, false));
  }
  if (JsonReader::Has(j, "constraints")) {
    if (!j["constraints"].is_array()) r.Expected(p + "/constraints", j["constraints"], "an array of constraints");
    for (std::size_t i = 0; i < j["constraints"].size(); ++i) {
      t.constraints.push_back(ReadTerm(r, j["constraints"][i], p + "/constraints/" + std::to_string(i), *study, true));
    }
  }
  if (JsonReader::Has(j, "optimizer")) ReadOptimizer(r, j["optimizer"], p + "/optimizer", *study, pagmo_method, &t.optimizer);
  if (t.optimizer.library == OptimizerLibrary::kCeres && t.optimizer.residual_scenarios.empty()) {
    for (std::size_t i = 0; i < study->scenarios.size(); ++i) t.optimizer.residual_scenarios.push_back(i);
  }
  CheckRules(r, [&](const OptionsCheck& c) { return TuningRules(t, *study, objective_optional, c); }, j, p);
  if (JsonReader::Has(j, "threads")) t.threads = static_cast<int>(r.Integer(j["threads"], p + "/threads", kTuningThreadsRange));
  if (JsonReader::Has(j, "failure_cost")) t.failure_cost = r.Number(j["failure_cost"], p + "/failure_cost");
  CheckOptions(r, t, j, p);
  study->tuning = t;
}

}  // namespace

std::string NameFromFileStem(const std::string& file) {
  std::string stem = file.substr(file.find_last_of('/') + 1);
  stem = stem.substr(0, stem.find_last_of('.'));
  // The rules of JsonReader::Name: the name becomes part of output file names.
  std::string name;
  for (char c : stem) {
    const char out = IsNameChar(c) ? c : '_';
    if (out == '_' && !name.empty() && name.back() == '_') continue;
    if (out == '.' && name.empty()) continue;
    name += out;
  }
  if (name.size() > 64) name.resize(64);
  return name.empty() ? "study" : name;
}

Study ParseStudy(const json& doc, const std::string& file) {
  const JsonReader r(file);
  r.CheckObject(doc, "", {"version", "name", "description", "plant", "controller_model", "simulation", "metrics",
                          "scenarios", "controllers", "tuning", "pareto", "uncertainty", "log",
                          "identification"});
  Study study;
  study.file = file;
  study.source = doc;
  if (JsonReader::Has(doc, "version")) {
    study.version = static_cast<int>(r.Integer(doc["version"], "/version", 1, 1));
  }
  if (JsonReader::Has(doc, "name")) {
    study.name = r.Name(doc["name"], "/name");
  } else {
    study.name = NameFromFileStem(file);
  }
  if (JsonReader::Has(doc, "description")) r.String(doc["description"], "/description");
  if (JsonReader::Has(doc, "plant")) ReadPlant(r, doc["plant"], "/plant", &study.plant);
  study.controller_model = study.plant.robot ? ControllerModel(study.plant.robot) : ControllerModel(study.plant.model);
  if (JsonReader::Has(doc, "controller_model") && doc["controller_model"].is_object()) {
    const json& cm = doc["controller_model"];
    r.CheckObject(cm, "/controller_model", {"robot", "gravity", "tip", "payload", "links"});
    study.controller_model = ControllerModel(ReadRobot(r, cm, "/controller_model", nullptr));
  } else if (JsonReader::Has(doc, "controller_model")) {
    study.controller_model = r.Choice<ModelType>(doc["controller_model"], "/controller_model", "\"paper\", \"consistent\"");
  }
  if (JsonReader::Has(doc, "simulation")) ReadSimulation(r, doc["simulation"], "/simulation", &study.simulation);
  if (JsonReader::Has(doc, "metrics")) ReadMetrics(r, doc["metrics"], "/metrics", &study.metrics);

  if (!JsonReader::Has(doc, "scenarios")) r.Fail("/scenarios", "missing; expected a non-empty array of scenarios");
  const json& scenarios = doc["scenarios"];
  if (!scenarios.is_array() || scenarios.empty()) r.Expected("/scenarios", scenarios, "a non-empty array of scenarios");
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    ScenarioOptions s;
    ReadScenario(r, scenarios[i], "/scenarios/" + std::to_string(i), study, &s);
    if (s.sensor) s.sensor->scenario_index = i;
    study.scenarios.push_back(s);
  }

  if (!JsonReader::Has(doc, "controllers")) r.Fail("/controllers", "missing; expected a non-empty array of controllers");
  const json& controllers = doc["controllers"];
  if (!controllers.is_array() || controllers.empty())
    r.Expected("/controllers", controllers, "a non-empty array of controllers");
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    ControllerSpec c;
    const std::string p = "/controllers/" + std::to_string(i);
    ReadController(r, controllers[i], p, &c);
    CheckRules(r, [&](const OptionsCheck& check) { return ControllerRules(c, study.controllers, i, check); },
               controllers[i], p);
    study.controllers.push_back(c);
  }
  if (JsonReader::Has(doc, "log")) {
    study.log.emplace();
    ReadLog(r, doc["log"], "/log", study, &*study.log);
  }
  if (JsonReader::Has(doc, "identification")) {
    study.identification.emplace();
    ReadIdentification(r, doc["identification"], "/identification", file, study.plant.robot.get(),
                       &*study.identification);
  }
  if (JsonReader::Has(doc, "uncertainty")) ReadUncertainty(r, doc["uncertainty"], "/uncertainty", &study);
  if (JsonReader::Has(doc, "tuning")) {
    ReadTuning(r, doc["tuning"], "/tuning", &study, JsonReader::Has(doc, "pareto"), PagmoParetoMethod(doc));
  }
  if (JsonReader::Has(doc, "pareto")) ReadPareto(r, doc["pareto"], "/pareto", &study);
  CheckPagmoStudy(r, doc, study);
  return study;
}

int ScenarioIndex(const Study& study, const std::string& name) {
  for (std::size_t i = 0; i < study.scenarios.size(); ++i) {
    if (study.scenarios[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int ControllerIndex(const Study& study, const std::string& name) {
  for (std::size_t i = 0; i < study.controllers.size(); ++i) {
    if (study.controllers[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

json ResolvedJson(const Study& study) {
  json doc;
  doc["version"] = study.version;
  doc["name"] = study.name;
  doc["plant"] = PlantJson(study.plant);
  const ControllerModel& cm = study.controller_model;
  doc["controller_model"] = cm.robot ? RobotJson(*cm.robot) : json(ToString(cm.type));
  const IntegratorOptions& in = study.simulation.integrator;
  json sim = {{"duration", study.simulation.duration}, {"output_step", study.simulation.output_step},
              {"rtol", in.rtol}, {"atol", in.atol}, {"integrator", ToString(in.type)}, {"max_steps", in.max_steps}};
  if (in.type == IntegratorType::kRk4) sim["step"] = in.rk4_step;
  doc["simulation"] = sim;
  doc["metrics"] = {{"settling_band", study.metrics.settling_band},
                    {"disturbance_band", study.metrics.disturbance_band},
                    {"torque_reversal_band", study.metrics.torque_reversal_band}};
  json scenarios = json::array();
  for (std::size_t i = 0; i < study.scenarios.size(); ++i) {
    const ScenarioOptions& s = study.scenarios[i];
    json sj;
    sj["name"] = s.name;
    if (s.reference.type == ReferenceType::kStep) {
      sj["reference"] = {{"type", "step"}, {"target", s.reference.target}};
    } else {
      sj["reference"] = {{"type", "cosine"}, {"offset", s.reference.offset}, {"amplitude", s.reference.amplitude},
                         {"omega", s.reference.omega}};
    }
    sj["initial_state"] = s.initial_state;
    json dist = json::array();
    for (const Disturbance& d : s.disturbances) {
      json dj = {{"joint", d.joint + 1}, {"start", d.start}, {"torque", d.torque}};
      if (d.end) dj["end"] = *d.end;
      dist.push_back(dj);
    }
    sj["disturbances"] = dist;
    sj["torque_limit"] = s.actuator.torque_limit ? json(*s.actuator.torque_limit) : json(nullptr);
    sj["sample_time"] = s.actuator.sample_time ? json(*s.actuator.sample_time) : json(nullptr);
    if (s.sensor) sj["sensor"] = SensorJson(*s.sensor);
    // Overrides stay partial, so that a pointer into /plant still reaches every scenario.
    const json& src = study.source;
    if (src.contains("scenarios") && src["scenarios"].is_array() && i < src["scenarios"].size() &&
        src["scenarios"][i].is_object() && src["scenarios"][i].contains("plant") &&
        !src["scenarios"][i]["plant"].is_null()) {
      sj["plant"] = src["scenarios"][i]["plant"];
    }
    scenarios.push_back(sj);
  }
  doc["scenarios"] = scenarios;
  json controllers = json::array();
  for (const ControllerSpec& c : study.controllers) controllers.push_back(ToJson(c));
  doc["controllers"] = controllers;
  if (study.log) doc["log"] = LogJson(*study.log);
  if (study.identification) doc["identification"] = IdentificationJson(*study.identification);
  return doc;
}

json ResolvedDocument(const Study& study) {
  json doc = ResolvedJson(study);
  for (const char* block : {"tuning", "pareto", "uncertainty"}) {
    if (study.source.contains(block)) doc[block] = study.source[block];
  }
  return doc;
}

json RelocatedDocument(const json& document, const std::string& study_file, const std::string& new_file) {
  json doc = document;
  const auto relocate = [&](json* block, const char* key) {
    if (!block->is_object() || !block->contains(key) || !(*block)[key].is_string()) return;
    json& path = (*block)[key];
    const std::string given = path.get<std::string>();
    if (!given.empty() && given[0] != '/') path = PathFrom(new_file, PathBeside(study_file, given));
  };
  if (doc.contains("plant")) relocate(&doc["plant"], "robot");
  if (doc.contains("controller_model")) relocate(&doc["controller_model"], "robot");
  if (doc.contains("scenarios") && doc["scenarios"].is_array()) {
    for (json& scenario : doc["scenarios"]) {
      if (scenario.is_object() && scenario.contains("plant")) relocate(&scenario["plant"], "robot");
    }
  }
  if (doc.contains("identification")) {
    relocate(&doc["identification"], "data");
    relocate(&doc["identification"], "robot");
  }
  return doc;
}

ControllerSpec ParseController(const json& controller, std::size_t index, const std::string& file) {
  ControllerSpec c;
  ReadController(JsonReader(file), controller, "/controllers/" + std::to_string(index), &c);
  return c;
}

Study LoadStudy(const std::string& path) { return ParseStudy(ReadJsonFile(path), path); }

namespace {
json Optional(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
}  // namespace

json ToJson(const JointMetrics& m) {
  json j = json::object();
  for (const MetricField<double>& f : kMetricTable<double>) {
    if (!f.per_joint()) continue;
    // iae_after is there exactly when the run had a disturbance and its metrics after it were computed.
    if (f.disturbance_only() && !m.iae_after) continue;
    j[f.name] = f.is_nullable() ? Optional(f.Of(m)) : NumberOrNull(*f.Of(m));
  }
  return j;
}

json ToJson(const RunMetrics& m) {
  json joints = json::array({ToJson(m.joints[0]), ToJson(m.joints[1])});
  json out = json::object();
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    const MetricField<double>& f = kMetricTable<double>[i];
    if (f.per_joint()) {
      if (!m.computed.HasIndex(i)) {
        for (json& j : joints) j.erase(f.name);
      }
    } else if (m.computed.HasIndex(i)) {
      out[f.name] = NumberOrNull(*f.Of(m, 0));
    }
  }
  out["joints"] = std::move(joints);
  return out;
}

json ToJson(const SolverStats& s) {
  json j = json::object();
  for (const SolverStatsField& f : kSolverStatsFields) j[f.name] = s.*f.member;
  return j;
}

json ToJson(const ControllerSpec& c) {
  const ControllerParams<double>& p = c.params;
  const auto pair = [](const Eigen::Vector2d& v) { return json::array({v(0), v(1)}); };
  json bs = {{"k1", pair(p.backstepping.k1)}, {"k2", pair(p.backstepping.k2)}};
  json pch = {{"KP", pair(p.pch.KP)}, {"KD", pair(p.pch.KD)}, {"a", json::array({p.pch.a(0), p.pch.a(1), p.pch.a(2)})}};
  json j = {{"name", c.name}, {"type", ToString(p.type)}};
  if (p.type == ControllerType::kBackstepping) {
    j.update(bs);
  } else if (p.type == ControllerType::kPch) {
    j.update(pch);
  } else {
    j["pch"] = pch;
    j["backstepping"] = bs;
    j["T_C"] = p.T_C;
    j["t1"] = p.t1;
    j["beta"] = p.beta ? json(*p.beta) : json(nullptr);
  }
  return j;
}

}  // namespace scaratune
