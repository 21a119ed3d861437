#include "scaratune/spec.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace scaratune {

using nlohmann::json;

SpecError::SpecError(const std::string& file, const std::string& pointer, const std::string& message)
    : std::runtime_error(file + ": " + (pointer.empty() ? std::string("") : pointer + ": ") + message),
      file_(file),
      pointer_(pointer) {}

namespace {

std::string Shown(const json& value) {
  std::string s = value.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

// Strict field access: every read names its JSON pointer.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& pointer, const std::string& message) const {
    throw SpecError(file_, pointer, message);
  }
  [[noreturn]] void Expected(const std::string& pointer, const json& value, const std::string& what) const {
    Fail(pointer, "expected " + what + ", got " + Shown(value));
  }

  void CheckObject(const json& j, const std::string& pointer, const std::set<std::string>& allowed) const {
    if (!j.is_object()) Expected(pointer, j, "an object");
    for (const auto& item : j.items()) {
      if (!allowed.count(item.key())) {
        std::string list;
        for (const std::string& k : allowed) list += (list.empty() ? "" : ", ") + k;
        Fail(pointer + "/" + item.key(), "unknown key \"" + item.key() + "\" (allowed here: " + list + ")");
      }
    }
  }

  static bool Has(const json& obj, const char* key) { return obj.contains(key) && !obj.at(key).is_null(); }

  double Number(const json& j, const std::string& pointer) const {
    if (!j.is_number() || j.is_boolean()) Expected(pointer, j, "a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) Expected(pointer, j, "a finite number");
    return v;
  }
  double Positive(const json& j, const std::string& pointer) const {
    const double v = Number(j, pointer);
    if (!(v > 0.0)) Expected(pointer, j, "a positive number");
    return v;
  }
  double NonNegative(const json& j, const std::string& pointer) const {
    const double v = Number(j, pointer);
    if (!(v >= 0.0)) Expected(pointer, j, "a non-negative number");
    return v;
  }
  long Integer(const json& j, const std::string& pointer, long lo, long hi) const {
    const std::string what = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!j.is_number() || j.is_boolean()) Expected(pointer, j, what);
    const double v = j.get<double>();
    if (!std::isfinite(v) || std::floor(v) != v || v < static_cast<double>(lo) || v > static_cast<double>(hi)) {
      Expected(pointer, j, what);
    }
    return static_cast<long>(v);
  }
  std::string String(const json& j, const std::string& pointer) const {
    if (!j.is_string()) Expected(pointer, j, "a string");
    return j.get<std::string>();
  }
  template <std::size_t N, typename Check>
  std::array<double, N> Array(const json& j, const std::string& pointer, const Check& check) const {
    if (!j.is_array() || j.size() != N) Expected(pointer, j, "an array of " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = check(j[i], pointer + "/" + std::to_string(i));
    return out;
  }
  std::array<double, 2> Pair(const json& j, const std::string& pointer, bool positive) const {
    return Array<2>(j, pointer, [&](const json& v, const std::string& p) {
      return positive ? Positive(v, p) : NonNegative(v, p);
    });
  }
  template <typename Enum>
  Enum Choice(const json& j, const std::string& pointer, const std::string& options) const {
    Enum e{};
    if (!j.is_string() || !FromString(j.get<std::string>(), &e)) Expected(pointer, j, "one of " + options);
    return e;
  }
  std::string Name(const json& j, const std::string& pointer) const {
    const std::string s = String(j, pointer);
    bool ok = !s.empty() && s.size() <= 64;
    for (char c : s) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.');
    if (!ok || s[0] == '.') Expected(pointer, j, "a name of 1-64 letters, digits, '_', '-' or '.'");
    return s;
  }

 private:
  std::string file_;
};

void ReadPlant(const Reader& r, const json& j, const std::string& p, PlantOptions* plant) {
  r.CheckObject(j, p, {"model", "inertia_scale", "viscous_friction", "coulomb_friction", "coulomb_velocity"});
  if (Reader::Has(j, "model")) plant->model = r.Choice<ModelType>(j["model"], p + "/model", "\"paper\", \"consistent\"");
  if (Reader::Has(j, "inertia_scale")) plant->inertia_scale = r.Positive(j["inertia_scale"], p + "/inertia_scale");
  if (Reader::Has(j, "viscous_friction"))
    plant->viscous_friction = r.Pair(j["viscous_friction"], p + "/viscous_friction", false);
  if (Reader::Has(j, "coulomb_friction"))
    plant->coulomb_friction = r.Pair(j["coulomb_friction"], p + "/coulomb_friction", false);
  if (Reader::Has(j, "coulomb_velocity"))
    plant->coulomb_velocity = r.Positive(j["coulomb_velocity"], p + "/coulomb_velocity");
}

void ReadSimulation(const Reader& r, const json& j, const std::string& p, SimulationOptions* sim) {
  r.CheckObject(j, p, {"duration", "output_step", "rtol", "atol", "integrator", "step", "max_steps"});
  if (Reader::Has(j, "duration")) sim->duration = r.Positive(j["duration"], p + "/duration");
  if (Reader::Has(j, "output_step")) sim->output_step = r.Positive(j["output_step"], p + "/output_step");
  if (sim->output_step > sim->duration) {
    r.Fail(p + "/output_step", "output_step " + Shown(sim->output_step) + " exceeds the duration " + Shown(sim->duration));
  }
  if (sim->duration / sim->output_step > 1e7) {
    r.Fail(p + "/output_step", "output_step " + Shown(sim->output_step) + " gives more than 1e7 output rows");
  }
  IntegratorOptions& in = sim->integrator;
  if (Reader::Has(j, "rtol")) {
    in.rtol = r.Number(j["rtol"], p + "/rtol");
    if (!(in.rtol >= 1e-13 && in.rtol < 1.0)) r.Expected(p + "/rtol", j["rtol"], "a number in [1e-13, 1)");
  }
  if (Reader::Has(j, "atol")) in.atol = r.Positive(j["atol"], p + "/atol");
  if (Reader::Has(j, "integrator"))
    in.type = r.Choice<IntegratorType>(j["integrator"], p + "/integrator", "\"adaptive\", \"rk4\"");
  if (Reader::Has(j, "step")) {
    if (in.type != IntegratorType::kRk4) r.Fail(p + "/step", "a fixed step applies only to \"integrator\": \"rk4\"");
    in.rk4_step = r.Positive(j["step"], p + "/step");
    if (sim->duration / in.rk4_step > 1e8) r.Fail(p + "/step", "step " + Shown(in.rk4_step) + " gives more than 1e8 steps");
  } else if (in.type == IntegratorType::kRk4) {
    r.Fail(p + "/step", "\"integrator\": \"rk4\" needs a fixed \"step\" in seconds");
  }
  if (Reader::Has(j, "max_steps")) in.max_steps = r.Integer(j["max_steps"], p + "/max_steps", 1, 1000000000L);
  if (in.type == IntegratorType::kRk4) {
    in.max_steps = std::max<long>(in.max_steps, static_cast<long>(std::ceil(sim->duration / in.rk4_step)) + 16);
  }
}

void ReadMetrics(const Reader& r, const json& j, const std::string& p, MetricsOptions* m) {
  r.CheckObject(j, p, {"settling_band", "disturbance_band"});
  if (Reader::Has(j, "settling_band")) {
    m->settling_band = r.Positive(j["settling_band"], p + "/settling_band");
    if (m->settling_band >= 1.0) r.Expected(p + "/settling_band", j["settling_band"], "a fraction in (0, 1)");
  }
  if (Reader::Has(j, "disturbance_band")) m->disturbance_band = r.Positive(j["disturbance_band"], p + "/disturbance_band");
}

void ReadReference(const Reader& r, const json& j, const std::string& p, ReferenceOptions* ref) {
  if (!j.is_object()) r.Expected(p, j, "an object");
  if (!Reader::Has(j, "type")) r.Fail(p + "/type", "missing; expected \"step\" or \"cosine\"");
  ref->type = r.Choice<ReferenceType>(j["type"], p + "/type", "\"step\", \"cosine\"");
  const auto number = [&](const json& v, const std::string& q) { return r.Number(v, q); };
  if (ref->type == ReferenceType::kStep) {
    r.CheckObject(j, p, {"type", "target"});
    if (Reader::Has(j, "target")) ref->target = r.Array<2>(j["target"], p + "/target", number);
  } else {
    r.CheckObject(j, p, {"type", "offset", "amplitude", "omega"});
    if (Reader::Has(j, "offset")) ref->offset = r.Array<2>(j["offset"], p + "/offset", number);
    if (Reader::Has(j, "amplitude")) ref->amplitude = r.Array<2>(j["amplitude"], p + "/amplitude", number);
    if (Reader::Has(j, "omega")) ref->omega = r.Positive(j["omega"], p + "/omega");
  }
}

void ReadScenario(const Reader& r, const json& j, const std::string& p, const Study& study, ScenarioOptions* s) {
  r.CheckObject(j, p, {"name", "reference", "initial_state", "disturbances", "torque_limit", "sample_time", "plant"});
  if (!Reader::Has(j, "name")) r.Fail(p + "/name", "missing; every scenario needs a name");
  s->name = r.Name(j["name"], p + "/name");
  if (!Reader::Has(j, "reference")) r.Fail(p + "/reference", "missing; expected an object with a \"type\"");
  ReadReference(r, j["reference"], p + "/reference", &s->reference);
  if (Reader::Has(j, "initial_state")) {
    s->initial_state =
        r.Array<4>(j["initial_state"], p + "/initial_state", [&](const json& v, const std::string& q) { return r.Number(v, q); });
  }
  if (Reader::Has(j, "disturbances")) {
    const json& list = j["disturbances"];
    const std::string lp = p + "/disturbances";
    if (!list.is_array()) r.Expected(lp, list, "an array of disturbances");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const json& d = list[i];
      const std::string dp = lp + "/" + std::to_string(i);
      r.CheckObject(d, dp, {"joint", "start", "end", "torque"});
      Disturbance dist;
      if (!Reader::Has(d, "joint")) r.Fail(dp + "/joint", "missing; expected 1 or 2");
      dist.joint = static_cast<int>(r.Integer(d["joint"], dp + "/joint", 1, 2)) - 1;
      if (!Reader::Has(d, "start")) r.Fail(dp + "/start", "missing; expected a start time in seconds");
      dist.start = r.NonNegative(d["start"], dp + "/start");
      if (Reader::Has(d, "end")) {
        dist.end = r.Number(d["end"], dp + "/end");
        if (!(*dist.end > dist.start)) r.Expected(dp + "/end", d["end"], "an end time after start " + Shown(dist.start));
      }
      if (!Reader::Has(d, "torque")) r.Fail(dp + "/torque", "missing; expected a torque in N·m");
      dist.torque = r.Number(d["torque"], dp + "/torque");
      if (dist.start >= study.simulation.duration) {
        r.Fail(dp + "/start", "start " + Shown(dist.start) + " is not before the end of the run " +
                                  Shown(study.simulation.duration));
      }
      s->disturbances.push_back(dist);
    }
  }
  if (Reader::Has(j, "torque_limit")) {
    const json& t = j["torque_limit"];
    const std::string tp = p + "/torque_limit";
    if (t.is_array()) {
      s->actuator.torque_limit = r.Pair(t, tp, true);
    } else {
      if (!t.is_number()) r.Expected(tp, t, "null, a positive number or an array of 2 positive numbers");
      const double v = r.Positive(t, tp);
      s->actuator.torque_limit = std::array<double, 2>{v, v};
    }
  }
  if (Reader::Has(j, "sample_time")) {
    s->actuator.sample_time = r.Positive(j["sample_time"], p + "/sample_time");
    if (study.simulation.duration / *s->actuator.sample_time > 1e7) {
      r.Fail(p + "/sample_time", "sample_time " + Shown(*s->actuator.sample_time) + " gives more than 1e7 samples");
    }
  }
  s->plant = study.plant;
  if (Reader::Has(j, "plant")) ReadPlant(r, j["plant"], p + "/plant", &s->plant);
}

void ReadBackstepping(const Reader& r, const json& j, const std::string& p, BacksteppingGains<double>* g) {
  r.CheckObject(j, p, {"k1", "k2"});
  if (Reader::Has(j, "k1")) {
    const auto v = r.Pair(j["k1"], p + "/k1", true);
    g->k1 << v[0], v[1];
  }
  if (Reader::Has(j, "k2")) {
    const auto v = r.Pair(j["k2"], p + "/k2", true);
    g->k2 << v[0], v[1];
  }
}

void ReadPch(const Reader& r, const json& j, const std::string& p, PchGains<double>* g) {
  r.CheckObject(j, p, {"KP", "KD", "a"});
  if (Reader::Has(j, "KP")) {
    const auto v = r.Pair(j["KP"], p + "/KP", true);
    g->KP << v[0], v[1];
  }
  if (Reader::Has(j, "KD")) {
    const auto v = r.Pair(j["KD"], p + "/KD", false);
    g->KD << v[0], v[1];
  }
  if (Reader::Has(j, "a")) {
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

void ReadController(const Reader& r, const json& j, const std::string& p, ControllerSpec* c) {
  if (!j.is_object()) r.Expected(p, j, "an object");
  if (!Reader::Has(j, "type")) r.Fail(p + "/type", "missing; expected \"backstepping\", \"pch\" or \"hybrid\"");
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
      if (Reader::Has(j, "pch")) {
        ReadPch(r, j["pch"], p + "/pch", &cp.pch);
      }
      if (Reader::Has(j, "backstepping")) ReadBackstepping(r, j["backstepping"], p + "/backstepping", &cp.backstepping);
      if (Reader::Has(j, "T_C")) cp.T_C = r.Positive(j["T_C"], p + "/T_C");
      if (Reader::Has(j, "t1")) cp.t1 = r.NonNegative(j["t1"], p + "/t1");
      if (Reader::Has(j, "beta")) cp.beta = r.Positive(j["beta"], p + "/beta");
      break;
  }
  c->name = Reader::Has(j, "name") ? r.Name(j["name"], p + "/name") : std::string(ToString(cp.type));
}

}  // namespace

Study ParseStudy(const json& doc, const std::string& file) {
  const Reader r(file);
  r.CheckObject(doc, "", {"version", "name", "description", "plant", "controller_model", "simulation", "metrics",
                          "scenarios", "controllers"});
  Study study;
  study.file = file;
  study.source = doc;
  if (Reader::Has(doc, "version")) {
    study.version = static_cast<int>(r.Integer(doc["version"], "/version", 1, 1));
  }
  if (Reader::Has(doc, "name")) {
    study.name = r.Name(doc["name"], "/name");
  } else {
    std::string stem = file.substr(file.find_last_of('/') + 1);
    stem = stem.substr(0, stem.find_last_of('.'));
    study.name = stem.empty() ? "study" : stem;
  }
  if (Reader::Has(doc, "description")) r.String(doc["description"], "/description");
  if (Reader::Has(doc, "plant")) ReadPlant(r, doc["plant"], "/plant", &study.plant);
  study.controller_model = study.plant.model;
  if (Reader::Has(doc, "controller_model")) {
    study.controller_model = r.Choice<ModelType>(doc["controller_model"], "/controller_model", "\"paper\", \"consistent\"");
  }
  if (Reader::Has(doc, "simulation")) ReadSimulation(r, doc["simulation"], "/simulation", &study.simulation);
  if (Reader::Has(doc, "metrics")) ReadMetrics(r, doc["metrics"], "/metrics", &study.metrics);

  if (!Reader::Has(doc, "scenarios")) r.Fail("/scenarios", "missing; expected a non-empty array of scenarios");
  const json& scenarios = doc["scenarios"];
  if (!scenarios.is_array() || scenarios.empty()) r.Expected("/scenarios", scenarios, "a non-empty array of scenarios");
  std::set<std::string> scenario_names;
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    ScenarioOptions s;
    const std::string p = "/scenarios/" + std::to_string(i);
    ReadScenario(r, scenarios[i], p, study, &s);
    if (!scenario_names.insert(s.name).second) r.Fail(p + "/name", "duplicate scenario name \"" + s.name + "\"");
    study.scenarios.push_back(s);
  }

  if (!Reader::Has(doc, "controllers")) r.Fail("/controllers", "missing; expected a non-empty array of controllers");
  const json& controllers = doc["controllers"];
  if (!controllers.is_array() || controllers.empty())
    r.Expected("/controllers", controllers, "a non-empty array of controllers");
  std::set<std::string> controller_names;
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    ControllerSpec c;
    const std::string p = "/controllers/" + std::to_string(i);
    ReadController(r, controllers[i], p, &c);
    if (!controller_names.insert(c.name).second) {
      r.Fail(p + "/name", "duplicate controller name \"" + c.name + "\" (give each controller a \"name\")");
    }
    study.controllers.push_back(c);
  }
  return study;
}

Study LoadStudy(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SpecError(path, "", "cannot open the file");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::parse_error& e) {
    std::string what = e.what();
    const std::size_t pos = what.find("] ");
    throw SpecError(path, "", "invalid JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
  } catch (const json::out_of_range& e) {
    std::string what = e.what();
    const std::size_t pos = what.find("] ");
    throw SpecError(path, "", "invalid JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)) +
                                  " (numbers must be finite doubles)");
  }
  return ParseStudy(doc, path);
}

namespace {
json Optional(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
}  // namespace

json ToJson(const JointMetrics& m) {
  json j = json::object();
  j["rise_time"] = Optional(m.rise_time);
  j["settling_time"] = Optional(m.settling_time);
  j["overshoot"] = Optional(m.overshoot);
  j["steady_state_error"] = Finite(m.steady_state_error);
  j["max_abs_error"] = Finite(m.max_abs_error);
  j["iae"] = Finite(m.iae);
  j["ise"] = Finite(m.ise);
  j["itae"] = Finite(m.itae);
  j["peak_torque"] = Finite(m.peak_torque);
  if (m.iae_after) {
    j["peak_deviation"] = Optional(m.peak_deviation);
    j["recovery_time"] = Optional(m.recovery_time);
    j["iae_after"] = Optional(m.iae_after);
  }
  return j;
}

json ToJson(const RunMetrics& m) {
  return json{{"joints", json::array({ToJson(m.joints[0]), ToJson(m.joints[1])})},
              {"control_energy", Finite(m.control_energy)}};
}

json ToJson(const SolverStats& s) {
  return json{{"accepted_steps", s.accepted_steps},
              {"rejected_steps", s.rejected_steps},
              {"rhs_evaluations", s.rhs_evaluations},
              {"jacobian_evaluations", s.jacobian_evaluations},
              {"lu_decompositions", s.lu_decompositions}};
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
