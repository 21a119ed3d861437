// The Python module `scaratune` (pybind11): studies, simulation, the tuning
// cost as a function for other optimisers, the tune / pareto commands, and a
// robot's rigid-body dynamics from its URDF.
// Bindings only: every result comes from the library functions the CLI uses.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/core/version.h"
#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/executor.h"
#include "scaratune/evaluation/runs.h"
#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"
#include "scaratune/outputs/pareto_report.h"
#include "scaratune/outputs/report.h"
#include "scaratune/outputs/tuning_report.h"
#include "scaratune/search/pareto.h"
#include "scaratune/search/study_check.h"
#include "scaratune/search/tuner.h"
#include "scaratune/study/spec.h"

namespace py = pybind11;
using nlohmann::json;

namespace {

py::object ToPython(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return py::none();
    case json::value_t::boolean: return py::bool_(j.get<bool>());
    case json::value_t::number_integer: return py::int_(j.get<std::int64_t>());
    case json::value_t::number_unsigned: return py::int_(j.get<std::uint64_t>());
    case json::value_t::number_float: return py::float_(j.get<double>());
    case json::value_t::string: return py::str(j.get_ref<const std::string&>());
    case json::value_t::array: {
      py::list out;
      for (const json& v : j) out.append(ToPython(v));
      return std::move(out);
    }
    case json::value_t::object: {
      py::dict out;
      for (const auto& [key, v] : j.items()) out[py::str(key)] = ToPython(v);
      return std::move(out);
    }
    default: throw std::runtime_error("scaratune: unexpected JSON value of type " + std::string(j.type_name()));
  }
}

// Escapes a key as a JSON pointer token (RFC 6901).
std::string PointerToken(const std::string& key) {
  std::string out;
  for (char c : key) out += c == '~' ? "~0" : c == '/' ? "~1" : std::string(1, c);
  return out;
}

// A study given as a dict: the same values the JSON reader accepts; anything
// else is a SpecError at its pointer.
json FromPython(py::handle value, const std::string& file, const std::string& pointer) {
  const auto bad = [&](const std::string& what) {
    return scaratune::SpecError(file, pointer.empty() ? "/" : pointer, what);
  };
  if (value.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>();
  if (py::isinstance<py::int_>(value)) return value.cast<std::int64_t>();
  if (py::isinstance<py::float_>(value)) {
    const double v = value.cast<double>();
    if (!std::isfinite(v)) throw bad("expected a finite number, got " + py::repr(value).cast<std::string>());
    return v;
  }
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::dict>(value)) {
    json out = json::object();
    for (const auto& [key, item] : value.cast<py::dict>()) {
      if (!py::isinstance<py::str>(key)) throw bad("keys must be strings, got " + py::repr(key).cast<std::string>());
      const std::string k = key.cast<std::string>();
      out[k] = FromPython(item, file, pointer + "/" + PointerToken(k));
    }
    return out;
  }
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    json out = json::array();
    std::size_t i = 0;
    for (py::handle item : value) out.push_back(FromPython(item, file, pointer + "/" + std::to_string(i++)));
    return out;
  }
  if (py::hasattr(value, "tolist")) return FromPython(value.attr("tolist")(), file, pointer);  // NumPy values
  throw bad("a " + py::str(value.get_type().attr("__name__")).cast<std::string>() + " is not a JSON value");
}

// Warnings of the report writers (gnuplot missing, ...) as Python warnings.
void Warn(const std::string& warnings) {
  if (!warnings.empty() && PyErr_WarnEx(PyExc_RuntimeWarning, warnings.c_str(), 1) != 0) {
    throw py::error_already_set();
  }
}

// Lets Ctrl-C stop a long tune / pareto call: the optimizer thread's progress
// callback takes the GIL at most every 100 ms and runs Python's signal
// handlers; a KeyboardInterrupt stops the study through TuneControl::stop.
class Interruptible {
 public:
  Interruptible() {
    control.stop = &stop_;
    control.progress = [this](const scaratune::TuneProgress&) { Poll(); };
  }
  // Re-raises the handler's exception, after the partial results are written.
  void RaiseIfInterrupted() {
    if (error_) {
      error_->restore();
      throw py::error_already_set();
    }
  }
  bool interrupted() const { return stop_.load(); }

  scaratune::TuneControl control;

 private:
  void Poll() {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(100) || stop_.load()) return;
    last_ = now;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      error_ = std::make_unique<py::error_already_set>();
      stop_.store(true);
    }
  }

  std::atomic<bool> stop_{false};
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  std::unique_ptr<py::error_already_set> error_;
};

py::array_t<double> Matrix(const std::vector<Eigen::Vector2d>& rows) {
  py::array_t<double> out({static_cast<py::ssize_t>(rows.size()), py::ssize_t{2}});
  auto m = out.mutable_unchecked<2>();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    for (int j = 0; j < 2; ++j) m(k, j) = rows[k](j);
  }
  return out;
}

py::dict TrajectoryDict(const scaratune::RunTrajectory& trajectory) {
  const auto n = static_cast<py::ssize_t>(trajectory.t.size());
  py::array_t<double> t(n), q({n, py::ssize_t{2}}), dq({n, py::ssize_t{2}});
  auto tv = t.mutable_unchecked<1>();
  auto qv = q.mutable_unchecked<2>();
  auto dqv = dq.mutable_unchecked<2>();
  for (py::ssize_t k = 0; k < n; ++k) {
    tv(k) = trajectory.t[k];
    for (int j = 0; j < 2; ++j) {
      qv(k, j) = trajectory.x[k](j);
      dqv(k, j) = trajectory.x[k](2 + j);
    }
  }
  py::dict out;
  out["t"] = t;
  out["q"] = q;
  out["dq"] = dq;
  out["qd"] = Matrix(trajectory.qd);
  out["tau"] = Matrix(trajectory.tau);
  return out;
}

// A loaded study and, if it has a tuning block, its Evaluator.
class PyStudy {
 public:
  explicit PyStudy(scaratune::Study study) : study_(std::move(study)) {
    if (study_.tuning) evaluator_ = std::make_unique<scaratune::Evaluator>(study_);
  }

  const scaratune::Study& study() const { return study_; }

  // The Evaluator of a study that can be tuned (CheckTunable's errors otherwise).
  const scaratune::Evaluator& TuningEvaluator() const {
    scaratune::CheckTunable(study_);
    return *evaluator_;
  }

  std::vector<std::string> ParameterNames() const {
    if (!study_.tuning) scaratune::CheckTunable(study_);
    std::vector<std::string> names;
    for (const auto& p : study_.tuning->parameters) names.push_back(p.path);
    return names;
  }

  py::array_t<double> Bounds() const {
    if (!study_.tuning) scaratune::CheckTunable(study_);
    const auto& parameters = study_.tuning->parameters;
    py::array_t<double> out({static_cast<py::ssize_t>(parameters.size()), py::ssize_t{2}});
    auto m = out.mutable_unchecked<2>();
    for (std::size_t i = 0; i < parameters.size(); ++i) {
      m(i, 0) = parameters[i].lower;
      m(i, 1) = parameters[i].upper;
    }
    return out;
  }

  std::vector<double> Values(const py::array_t<double, py::array::c_style | py::array::forcecast>& values) const {
    const std::size_t n = TuningEvaluator().space().size();
    if (values.ndim() != 1 || static_cast<std::size_t>(values.shape(0)) != n) {
      throw py::value_error("expected " + std::to_string(n) + " parameter values (Study.parameter_names), got an array of shape " +
                            ShapeString(values));
    }
    return std::vector<double>(values.data(), values.data() + n);
  }

  py::list Simulate() const {
    std::vector<scaratune::RunRecord> runs;
    std::vector<scaratune::RunTrajectory> trajectories;
    json summary;
    {
      py::gil_scoped_release release;
      runs = scaratune::SimulateStudy(study_);
      summary = scaratune::SummaryJson(study_, runs);
      for (const auto& run : runs) trajectories.push_back(scaratune::SampleTrajectory(study_, run));
    }
    py::list out;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      json entry = summary["runs"][i];
      entry.erase("csv");
      py::dict run = ToPython(entry);
      run["trajectory"] = TrajectoryDict(trajectories[i]);
      out.append(run);
    }
    return out;
  }

  double Cost(const py::array_t<double, py::array::c_style | py::array::forcecast>& values) const {
    const scaratune::Evaluator& evaluator = TuningEvaluator();
    const std::vector<double> x = Values(values);
    py::gil_scoped_release release;
    return evaluator.Evaluate(x).cost;
  }

  py::array_t<double> CostBatch(const py::array_t<double, py::array::c_style | py::array::forcecast>& batch,
                                std::optional<int> threads) const {
    const scaratune::Evaluator& evaluator = TuningEvaluator();
    const std::size_t n = evaluator.space().size();
    if (batch.ndim() != 2 || static_cast<std::size_t>(batch.shape(1)) != n) {
      throw py::value_error("expected an array of shape (m, " + std::to_string(n) + ") (Study.parameter_names), got " +
                            ShapeString(batch));
    }
    if (threads && *threads < 0) throw py::value_error("threads must be >= 0 (0: all cores)");
    const auto m = static_cast<std::size_t>(batch.shape(0));
    std::vector<std::vector<double>> candidates(m);
    for (std::size_t i = 0; i < m; ++i) candidates[i].assign(batch.data() + i * n, batch.data() + (i + 1) * n);
    py::array_t<double> out(static_cast<py::ssize_t>(m));
    double* costs = out.mutable_data();
    {
      py::gil_scoped_release release;
      const scaratune::ThreadExecutor executor(threads ? *threads : study_.tuning->threads);
      const std::vector<scaratune::CostResult> results = evaluator.EvaluateBatch(candidates, executor);
      for (std::size_t i = 0; i < m; ++i) costs[i] = results[i].cost;
    }
    return out;
  }

  py::object Evaluate(const py::array_t<double, py::array::c_style | py::array::forcecast>& values) const {
    const scaratune::Evaluator& evaluator = TuningEvaluator();
    const std::vector<double> x = Values(values);
    scaratune::CostResult result;
    {
      py::gil_scoped_release release;
      result = evaluator.Evaluate(x);
    }
    json out = scaratune::ToJson(result);
    out["parameters"] = evaluator.space().ValuesJson(x);
    return ToPython(out);
  }

  py::object Tune(const std::optional<std::string>& out_dir) const {
    scaratune::CheckTunable(study_);
    Interruptible interrupt;
    scaratune::TuningResult result;
    {
      py::gil_scoped_release release;
      result = scaratune::Tune(study_, interrupt.control);
    }
    const std::string status = interrupt.interrupted() ? "interrupted" : "complete";
    if (out_dir) {
      std::string warnings;
      {
        py::gil_scoped_release release;
        scaratune::WriteTuningOutputs(study_, result, status, *out_dir, &warnings);
      }
      Warn(warnings);
    }
    interrupt.RaiseIfInterrupted();
    return ToPython(scaratune::TuningResultJson(study_, result, status));
  }

  py::object Pareto(const std::optional<std::string>& out_dir) const {
    scaratune::CheckParetoStudy(study_);
    Interruptible interrupt;
    scaratune::ParetoResult result;
    {
      py::gil_scoped_release release;
      result = scaratune::RunPareto(study_, interrupt.control);
    }
    if (out_dir) {
      std::string warnings;
      {
        py::gil_scoped_release release;
        scaratune::WriteParetoOutputs(study_, result, *out_dir, &warnings);
      }
      Warn(warnings);
    }
    interrupt.RaiseIfInterrupted();
    return ToPython(scaratune::ParetoResultJson(study_, result));
  }

 private:
  static std::string ShapeString(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
    return s + (a.ndim() == 1 ? ",)" : ")");
  }

  scaratune::Study study_;
  std::unique_ptr<scaratune::Evaluator> evaluator_;
};

PyStudy LoadStudy(py::object source) {
  if (py::isinstance<py::dict>(source)) {
    const std::string file = "<dict>";
    return PyStudy(scaratune::ParseSearchableStudy(FromPython(source, file, ""), file));
  }
  const py::object os = py::module_::import("os");
  const std::string path = os.attr("fspath")(source).cast<std::string>();  // str or os.PathLike
  py::gil_scoped_release release;
  return PyStudy(scaratune::LoadSearchableStudy(path));
}

// A serial arm from its URDF (model/urdf.h) with its dynamics
// (model/rigid_body_dynamics.h) on NumPy vectors. Dynamic-size storage, so a
// chain of any length works (the fixed-size path is for the simulator).
class PyRobot {
 public:
  using Vector = scaratune::JointVector<double, Eigen::Dynamic>;
  using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

  PyRobot(scaratune::Chain chain, std::string file, const std::optional<std::vector<double>>& gravity)
      : chain_(std::move(chain)), file_(std::move(file)) {
    if (gravity) {
      if (gravity->size() != 3 || !std::isfinite((*gravity)[0]) || !std::isfinite((*gravity)[1]) ||
          !std::isfinite((*gravity)[2])) {
        throw py::value_error("gravity_vector: expected 3 finite numbers (m/s², in the root link's frame), got " +
                              std::to_string(gravity->size()) + " numbers");
      }
      gravity_ = Eigen::Vector3d((*gravity)[0], (*gravity)[1], (*gravity)[2]);
    }
  }

  const scaratune::Chain& chain() const { return chain_; }
  const std::string& file() const { return file_; }
  const Eigen::Vector3d& gravity() const { return gravity_; }

  py::array_t<double> MassMatrix(const Array& q) const {
    const Eigen::MatrixXd M = scaratune::MassMatrix(chain_, Joints(q, "q"));
    const auto n = static_cast<py::ssize_t>(M.rows());
    py::array_t<double> out({n, n});
    auto m = out.mutable_unchecked<2>();
    for (py::ssize_t r = 0; r < n; ++r) {
      for (py::ssize_t c = 0; c < n; ++c) m(r, c) = M(r, c);
    }
    return out;
  }
  py::array_t<double> Coriolis(const Array& q, const Array& dq) const {
    return ToArray(scaratune::BiasForces(chain_, Joints(q, "q"), Joints(dq, "dq"), Eigen::Vector3d::Zero().eval()));
  }
  py::array_t<double> Gravity(const Array& q) const {
    return ToArray(scaratune::GravityTorques(chain_, Joints(q, "q"), gravity_));
  }
  py::array_t<double> InverseDynamics(const Array& q, const Array& dq, const Array& ddq) const {
    return ToArray(scaratune::InverseDynamics(chain_, Joints(q, "q"), Joints(dq, "dq"), Joints(ddq, "ddq"), gravity_));
  }

 private:
  // One finite number per joint, or a ValueError naming the argument.
  Vector Joints(const Array& a, const char* name) const {
    const int n = chain_.dof();
    if (a.ndim() != 1 || a.shape(0) != n) {
      std::string shape = "(";
      for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
      shape += a.ndim() == 1 ? ",)" : ")";
      throw py::value_error(std::string(name) + ": expected shape (" + std::to_string(n) +
                            ",), one value per joint of '" + chain_.name + "', got an array of shape " + shape);
    }
    Vector v(n);
    for (int i = 0; i < n; ++i) {
      v(i) = a.data()[i];
      if (!std::isfinite(v(i))) throw py::value_error(std::string(name) + "[" + std::to_string(i) + "] is not finite");
    }
    return v;
  }
  static py::array_t<double> ToArray(const Vector& v) {
    py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
    for (Eigen::Index i = 0; i < v.size(); ++i) out.mutable_data()[i] = v(i);
    return out;
  }

  scaratune::Chain chain_;
  std::string file_;
  Eigen::Vector3d gravity_{0.0, 0.0, -9.81};
};

PyRobot LoadRobot(py::object path, const std::optional<std::string>& tip,
                  const std::optional<std::vector<double>>& gravity) {
  const py::object os = py::module_::import("os");
  const std::string file = os.attr("fspath")(path).cast<std::string>();  // str or os.PathLike
  scaratune::Chain chain;
  {
    py::gil_scoped_release release;
    chain = scaratune::ReadUrdfChain(file, tip.value_or(""));
  }
  return PyRobot(std::move(chain), file, gravity);
}

}  // namespace

PYBIND11_MODULE(scaratune, m) {
  m.doc() =
      "scaratune: tuning the controllers of the 2-DOF SCARA robot by optimisation.\n\n"
      "    study = scaratune.load_study('studies/tuning/hybrid_step_torque_limit.json')\n"
      "    study.cost(x), study.cost_batch(X)   # the tuning cost, as `scaratune tune` computes it\n"
      "    study.simulate(), study.tune(), study.pareto()\n"
      "    robot = scaratune.Robot('data/robots/ur5_like.urdf')\n"
      "    robot.mass_matrix(q), robot.coriolis(q, dq), robot.gravity(q), robot.inverse_dynamics(q, dq, ddq)\n\n"
      "Study files are described in the README (\"Study files\", \"Tuning studies\").";
  m.attr("__version__") = scaratune::Version();

  // Owned by the module for the life of the interpreter.
  static PyObject* spec_error = PyErr_NewExceptionWithDoc(
      "scaratune.SpecError",
      "A study the rules reject: a ValueError whose message names the file and the JSON pointer of the field "
      "(also its .file and .pointer attributes).",
      PyExc_ValueError, nullptr);
  if (!spec_error) throw py::error_already_set();
  m.attr("SpecError") = py::reinterpret_borrow<py::object>(spec_error);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const scaratune::SpecError& e) {
      py::object error = py::reinterpret_borrow<py::object>(spec_error)(py::str(e.what()));
      error.attr("file") = e.file();
      error.attr("pointer") = e.pointer();
      PyErr_SetObject(spec_error, error.ptr());
    }
  });
  static PyObject* robot_error = PyErr_NewExceptionWithDoc(
      "scaratune.RobotError",
      "A URDF the robot reader rejects: a ValueError whose message names the file, the URDF element and, when "
      "known, its line (also its .file, .element and .line attributes; line 0 when unknown).",
      PyExc_ValueError, nullptr);
  if (!robot_error) throw py::error_already_set();
  m.attr("RobotError") = py::reinterpret_borrow<py::object>(robot_error);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const scaratune::RobotError& e) {
      py::object error = py::reinterpret_borrow<py::object>(robot_error)(py::str(e.what()));
      error.attr("file") = e.file();
      error.attr("element") = e.element();
      error.attr("line") = e.line();
      PyErr_SetObject(robot_error, error.ptr());
    }
  });

  py::class_<PyStudy>(m, "Study",
                      "A validated study (load it with load_study). Immutable; its methods may be called from "
                      "several Python threads at once.")
      .def_property_readonly("name", [](const PyStudy& s) { return s.study().name; }, "The study's name.")
      .def_property_readonly("file", [](const PyStudy& s) { return s.study().file; },
                             "The file it was read from ('<dict>' for a dict).")
      .def_property_readonly("scenarios",
                             [](const PyStudy& s) {
                               std::vector<std::string> names;
                               for (const auto& sc : s.study().scenarios) names.push_back(sc.name);
                               return names;
                             },
                             "Scenario names, in file order.")
      .def_property_readonly("controllers",
                             [](const PyStudy& s) {
                               std::vector<std::string> names;
                               for (const auto& c : s.study().controllers) names.push_back(c.name);
                               return names;
                             },
                             "Controller names, in file order.")
      .def_property_readonly("parameter_names", &PyStudy::ParameterNames,
                             "The tuning parameters' JSON pointers (tuning.parameters[].path), in the order of "
                             "the value vectors of cost, cost_batch and evaluate. ValueError without a tuning block.")
      .def_property_readonly("initial_values",
                             [](const PyStudy& s) {
                               if (!s.study().tuning) scaratune::CheckTunable(s.study());
                               return scaratune::ParameterSpace(s.study().tuning->parameters).InitialValues();
                             },
                             "The study's own value of each tuning parameter (its starting point and the "
                             "baseline of tune), in the order of parameter_names.")
      .def_property_readonly("bounds", &PyStudy::Bounds,
                             "Array of shape (n, 2): lower and upper bound of each tuning parameter (in values, "
                             "not the unit cube of log-scaled parameters).")
      .def("simulate", &PyStudy::Simulate,
           "Simulates every scenario x controller (in parallel, the GIL released). Returns one dict per run "
           "with 'scenario', 'controller', 'status', 'metrics' (as in summary.json; None for a failed run), "
           "'solver' (counters), failure details where the run failed, and 'trajectory': NumPy arrays on the "
           "output grid, 't' (n,), 'q', 'dq', 'qd', 'tau' (n, 2).")
      .def("cost", &PyStudy::Cost, py::arg("values"),
           "The tuning cost of one candidate (values in the order of parameter_names), exactly as "
           "`scaratune tune` computes it: objective terms summed, or tuning.failure_cost for a candidate whose "
           "simulation fails or that the spec rules reject. Constraints are not part of it: see evaluate. "
           "Releases the GIL.")
      .def("cost_batch", &PyStudy::CostBatch, py::arg("values"), py::arg("threads") = py::none(),
           "Costs of a batch, an array of shape (m, n), as an array of shape (m,): the candidates are "
           "evaluated in parallel (threads: default the study's tuning.threads, 0 = all cores) with the GIL "
           "released. Equal to [cost(x) for x in values].")
      .def("evaluate", &PyStudy::Evaluate, py::arg("values"),
           "One candidate in full: {'cost', 'objective_terms', 'constraints' (g_i, feasible if <= 0), "
           "'feasible', 'parameters' {pointer: value}, and for a failed one 'failure' and 'failure_kind'}.")
      .def("tune", &PyStudy::Tune, py::arg("out_dir") = py::none(),
           "Runs the study's tuning block as `scaratune tune` does and returns the result.json document as a "
           "dict. With out_dir, writes result.json, best_spec.json, best_gains.csv, history.csv and history.png "
           "there (no journal). Ctrl-C stops it (partial results are written, then KeyboardInterrupt is raised).")
      .def("pareto", &PyStudy::Pareto, py::arg("out_dir") = py::none(),
           "Runs the study's pareto block as `scaratune pareto` does and returns the pareto.json document as a "
           "dict. With out_dir, writes pareto.json, front.csv, front.png and front/<i>.json there (no journal).")
      .def("__repr__", [](const PyStudy& s) {
        return "<scaratune.Study '" + s.study().name + "': " + std::to_string(s.study().scenarios.size()) +
               " scenarios x " + std::to_string(s.study().controllers.size()) + " controllers>";
      });

  m.def("load_study", &LoadStudy, py::arg("source"),
        "Reads and validates a study: a path (str or os.PathLike) to a study file, or a dict with the file's "
        "content. Every rule of the study reader applies; a rejected study raises scaratune.SpecError (a "
        "ValueError) whose message names the file ('<dict>' for a dict) and the JSON pointer of the field, "
        "also given as its .file and .pointer attributes.");

  py::class_<PyRobot>(m, "Robot",
                      "A serial arm read from its URDF: the chain of revolute, continuous and prismatic joints from "
                      "the root link to one tip (fixed joints merged into their links), with its rigid-body "
                      "dynamics tau = M(q) ddq + C(q, dq) dq + g(q). Vectors are NumPy arrays (or sequences) of "
                      "one float per joint, root to tip, in rad, rad/s, rad/s² (m, m/s, m/s² for a prismatic "
                      "joint); torques in N·m (N). A vector of the wrong length or with a non-finite entry raises "
                      "ValueError naming the argument. Immutable.")
      .def(py::init(&LoadRobot), py::arg("path"), py::arg("tip") = py::none(), py::arg("gravity_vector") = py::none(),
           "Reads the URDF at path (str or os.PathLike). tip: the last link of the chain (None: the one leaf of a "
           "tree without branches). gravity_vector: the gravitational acceleration in the root link's frame, 3 "
           "numbers in m/s² (None: (0, 0, -9.81)). A file the reader rejects (malformed XML, a branching tree "
           "without a tip, a floating or planar joint, a moving link without inertia, ...) raises "
           "scaratune.RobotError (a ValueError) naming the file and the element.")
      .def_property_readonly("name", [](const PyRobot& r) { return r.chain().name; }, "The URDF's robot name.")
      .def_property_readonly("file", &PyRobot::file, "The path it was read from, as given.")
      .def_property_readonly("dof", [](const PyRobot& r) { return r.chain().dof(); },
                             "The number of moving joints, n.")
      .def_property_readonly("joint_names", [](const PyRobot& r) { return r.chain().JointNames(); },
                             "The moving joints' names, root to tip (the order of every vector).")
      .def_property_readonly("link_names", [](const PyRobot& r) { return r.chain().LinkNames(); },
                             "The links the joints move, root to tip (links fixed to them are merged in).")
      .def_property_readonly("gravity_vector",
                             [](const PyRobot& r) {
                               return std::vector<double>(r.gravity().data(), r.gravity().data() + 3);
                             },
                             "The gravitational acceleration in the root link's frame, m/s².")
      .def("mass_matrix", &PyRobot::MassMatrix, py::arg("q"),
           "M(q), the joint-space inertia matrix: an (n, n) array, symmetric positive definite, kg·m² (kg for "
           "prismatic joints). Composite-rigid-body algorithm.")
      .def("coriolis", &PyRobot::Coriolis, py::arg("q"), py::arg("dq"),
           "C(q, dq) dq, the Coriolis and centripetal torques (the vector, without gravity): an (n,) array. "
           "Recursive Newton-Euler with ddq = 0 and no gravity.")
      .def("gravity", &PyRobot::Gravity, py::arg("q"),
           "g(q), the torque that holds the arm still at q against gravity_vector: an (n,) array.")
      .def("inverse_dynamics", &PyRobot::InverseDynamics, py::arg("q"), py::arg("dq"), py::arg("ddq"),
           "The joint torques M(q) ddq + C(q, dq) dq + g(q) that give the acceleration ddq: an (n,) array. "
           "Recursive Newton-Euler.")
      .def("__repr__", [](const PyRobot& r) {
        return "<scaratune.Robot '" + r.chain().name + "': " + std::to_string(r.chain().dof()) + " joints, " +
               r.chain().root_link + " to " + r.chain().tip_link + ">";
      });
}
