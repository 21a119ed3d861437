// A study's plant and controller model as a 2-joint URDF robot (model/urdf_robot.h,
// the robot path of simulation/simulator.h, the study reader's src/study/spec_robot.cc):
//  - the paper's SCARA as a URDF reproduces methods_step_consistent's metrics (issue 28);
//  - gravity: a vertical 2-link arm against the textbook M(q) and g(q), held at rest by the
//    backstepping law's g(q) and falling without it;
//  - Jet gradients through the robot path against central differences;
//  - the reader: payloads, write-back, uncertain payload pointers and bad input;
//  - files: tune's best_spec.json finds the study's robots from the results folder,
//    and a robustness run reads its URDF once, not once per sample.
#include <cmath>
#include <fstream>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>

#include <ceres/jet.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "scaratune/core/files.h"
#include "scaratune/evaluation/robustness.h"
#include "scaratune/metrics/metrics.h"
#include "scaratune/outputs/tuning_report.h"
#include "scaratune/model/urdf.h"
#include "scaratune/model/urdf_robot.h"
#include "scaratune/simulation/simulator.h"
#include "scaratune/study/spec.h"
#include "scaratune/uncertainty/uncertainty.h"
#include "test_util.h"

namespace scaratune {
namespace robot_plant_test {

using nlohmann::json;

std::string SourcePath(const std::string& relative) { return std::string(SCARATUNE_SOURCE_DIR) + "/" + relative; }

json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

// Every number of `a` within `rel` (relative) or `floor` (absolute) of `b`'s
// at the same place; the same shape.
void ExpectNumbersNear(const json& a, const json& b, double rel, double floor, const std::string& at) {
  ASSERT_EQ(a.type(), b.type()) << at;
  if (a.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    EXPECT_LE(std::abs(x - y), rel * std::max(std::abs(x), std::abs(y)) + floor) << at << ": " << x << " vs " << y;
  } else if (a.is_object()) {
    ASSERT_EQ(a.size(), b.size()) << at;
    for (auto it = a.begin(); it != a.end(); ++it) {
      ASSERT_TRUE(b.contains(it.key())) << at << "/" << it.key();
      ExpectNumbersNear(it.value(), b[it.key()], rel, floor, at + "/" + it.key());
    }
  } else if (a.is_array()) {
    ASSERT_EQ(a.size(), b.size()) << at;
    for (std::size_t i = 0; i < a.size(); ++i) ExpectNumbersNear(a[i], b[i], rel, floor, at + "/" + std::to_string(i));
  } else {
    EXPECT_EQ(a, b) << at;
  }
}

// The study with its robots' planar pairs taken away (model/planar_pair.h), so
// that it simulates on the recursive algorithms; a robot shared by the plant
// and the controller's model stays shared.
std::shared_ptr<const UrdfRobot> WithoutPlanarPair(const std::shared_ptr<const UrdfRobot>& robot) {
  if (!robot) return robot;
  auto copy = std::make_shared<UrdfRobot>(*robot);
  copy->planar_pair.reset();
  return copy;
}

Study OnTheRecursivePath(Study study) {
  std::map<const UrdfRobot*, std::shared_ptr<const UrdfRobot>> copies;  // each robot once
  const auto recursive = [&](std::shared_ptr<const UrdfRobot>& robot) {
    if (!robot) return;
    auto& copy = copies[robot.get()];
    if (!copy) copy = WithoutPlanarPair(robot);
    robot = copy;
  };
  recursive(study.plant.robot);
  recursive(study.controller_model.robot);
  for (ScenarioOptions& scenario : study.scenarios) recursive(scenario.plant.robot);
  return study;
}

json MetricsOf(const Study& study, std::size_t controller) {
  const ControllerParams<double>& c = study.controllers[controller].params;
  const ScenarioOptions& scenario = study.scenarios[0];
  const SimulationResult<double> r = Simulate<double>(study.controller_model, c, scenario, study.simulation);
  EXPECT_EQ(r.status, SolverStatus::kOk) << r.message;
  return ToJson(ComputeMetrics(ClosedLoop<double>(study.controller_model, c, scenario), r, study.metrics));
}

// Issue 28's Done-when: data/robots/paper_scara.urdf as the plant and the
// controller's model gives methods_step_consistent's metrics to 1e-9 relative,
// for each of its three controllers; and as the plant only (the controller on
// the hand-coded consistent model), for the hybrid. Metrics whose size is
// below the study's atol (1e-9: the overshoot of 1e-13 %, e(T) of 1e-12 rad,
// ITAE's tail) are the integrator's noise, which a round-off change of the
// right-hand side moves (measured: up to 6.5e-10 in the metric's unit, ITAE
// 4e-7 relative): those agree to 1e-9 absolute. A sign error in one C(q, dq)
// term (the velocity product of JointPoses' child frame) fails this test.
TEST(RobotPlant, PaperScaraUrdfReproducesTheConsistentStudy) {
  const std::string file = SourcePath("studies/paper/methods_step_consistent.json");
  const Study consistent = LoadStudy(file);
  const double kAtol = consistent.simulation.integrator.atol;
  ASSERT_EQ(kAtol, 1e-9);
  json doc = ReadJson(file);
  doc["plant"] = {{"robot", "../../data/robots/paper_scara.urdf"}};  // beside the study file
  const Study robot = ParseStudy(doc, file);
  ASSERT_TRUE(robot.plant.robot);
  ASSERT_TRUE(robot.controller_model.robot);  // the plant's, by default
  ASSERT_TRUE(robot.plant.robot->planar_pair);  // the closed form, and the recursive algorithms:
  const Study recursive = OnTheRecursivePath(robot);
  ASSERT_FALSE(recursive.plant.robot->planar_pair);
  ASSERT_EQ(robot.controllers.size(), 3u);
  for (std::size_t c = 0; c < robot.controllers.size(); ++c) {
    SCOPED_TRACE(robot.controllers[c].name);
    const json expected = MetricsOf(consistent, c);
    ExpectNumbersNear(MetricsOf(robot, c), expected, 1e-9, kAtol, "planar pair");
    ExpectNumbersNear(MetricsOf(recursive, c), expected, 1e-9, kAtol, "recursive");
  }
  doc["controller_model"] = "consistent";
  const Study plant_only = ParseStudy(doc, file);
  ASSERT_FALSE(plant_only.controller_model.robot);
  ExpectNumbersNear(MetricsOf(plant_only, 2), MetricsOf(consistent, 2), 1e-9, kAtol, "plant only");
}

// A 2-link arm in the vertical x–z plane (axes −y, gravity −z): q = 0 points
// both links along x. Textbook planar-arm terms (Spong, Hutchinson, Vidyasagar,
// "Robot Modeling and Control", §7.4.1), written here independently of the chain.
constexpr double kM1 = 1.2, kM2 = 0.8, kL1 = 0.4, kC1 = 0.2, kC2 = 0.15, kI1 = 0.02, kI2 = 0.01, kG = 9.81;

std::string VerticalArmUrdf() {
  const auto link = [](const char* name, double m, double c, double I) {
    return std::string("<link name=\"") + name + "\"><inertial><origin xyz=\"" + std::to_string(c) +
           " 0 0\"/><mass value=\"" + std::to_string(m) + "\"/><inertia ixx=\"" + std::to_string(I / 10) +
           "\" ixy=\"0\" ixz=\"0\" iyy=\"" + std::to_string(I) + "\" iyz=\"0\" izz=\"" + std::to_string(I) +
           "\"/></inertial></link>";
  };
  return std::string("<robot name=\"vertical2\"><link name=\"base\"/>") +
         "<joint name=\"shoulder\" type=\"revolute\"><parent link=\"base\"/><child link=\"upper\"/>"
         "<axis xyz=\"0 -1 0\"/><limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"10\"/></joint>" +
         link("upper", kM1, kC1, kI1) +
         "<joint name=\"elbow\" type=\"revolute\"><parent link=\"upper\"/><child link=\"fore\"/>"
         "<origin xyz=\"" + std::to_string(kL1) + " 0 0\"/><axis xyz=\"0 -1 0\"/>"
         "<limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"10\"/></joint>" +
         link("fore", kM2, kC2, kI2) + "</robot>";
}

std::shared_ptr<const UrdfRobot> VerticalArm(const Eigen::Vector3d& gravity) {
  UrdfRobot robot;
  robot.file = "vertical2.urdf";
  robot.gravity = gravity;
  robot.chain = ParseUrdfChain(VerticalArmUrdf(), "", robot.file);
  return std::make_shared<const UrdfRobot>(robot);
}

// A step to q0 from rest at q0, on `plant`.
ScenarioOptions RestingOn(const std::shared_ptr<const UrdfRobot>& plant, const Eigen::Vector2d& q0) {
  ScenarioOptions scenario;
  scenario.reference.type = ReferenceType::kStep;
  scenario.reference.target = {q0(0), q0(1)};
  scenario.initial_state = {q0(0), q0(1), 0.0, 0.0};
  scenario.plant.robot = plant;
  return scenario;
}

ControllerParams<double> WeakBackstepping() {
  ControllerParams<double> bs;
  bs.type = ControllerType::kBackstepping;
  bs.backstepping.k1 = Eigen::Vector2d(2.0, 2.0);
  bs.backstepping.k2 = Eigen::Vector2d(2.0, 2.0);
  return bs;
}

// The loop's q̈ at rest at q0 is the textbook −M⁻¹ g(q0) (its law compensates no gravity).
void ExpectTextbookFall(ClosedLoop<double> loop, const Eigen::Vector2d& q0) {
  const double c1 = std::cos(q0(0)), c12 = std::cos(q0(0) + q0(1)), c2 = std::cos(q0(1));
  const double g2 = kM2 * kC2 * kG * c12, g1 = (kM1 * kC1 + kM2 * kL1) * kG * c1 + g2;
  Eigen::Matrix2d M;
  M(0, 0) = kM1 * kC1 * kC1 + kM2 * (kL1 * kL1 + kC2 * kC2 + 2 * kL1 * kC2 * c2) + kI1 + kI2;
  M(0, 1) = M(1, 0) = kM2 * (kC2 * kC2 + kL1 * kC2 * c2) + kI2;
  M(1, 1) = kM2 * kC2 * kC2 + kI2;
  const Eigen::Vector2d fall = -M.inverse() * Eigen::Vector2d(g1, g2);
  DiscreteState<double> mode;
  loop.SetMode(&mode);
  Eigen::Vector4d x0(q0(0), q0(1), 0.0, 0.0), dx;
  loop.Derivative(0.0, x0, &dx);
  for (int j = 0; j < 2; ++j) EXPECT_NEAR(dx(2 + j), fall(j), 1e-12 * fall.norm()) << "joint " << j + 1;
}

TEST(RobotPlant, VerticalArmIsHeldByTheGravityTermAndFallsWithoutIt) {
  const Eigen::Vector3d gravity(0.0, 0.0, -kG);
  const auto plant = VerticalArm(gravity);
  const auto blind = VerticalArm(Eigen::Vector3d::Zero());  // the controller ignores gravity
  const Eigen::Vector2d q0(0.3, -0.7);
  const ScenarioOptions scenario = RestingOn(plant, q0);
  const ControllerParams<double> bs = WeakBackstepping();
  // At rest on the target, the law without g(q) applies no torque: q̈ = −M⁻¹ g, textbook.
  ExpectTextbookFall(ClosedLoop<double>(ControllerModel(blind), bs, scenario), q0);

  SimulationOptions sim;
  sim.duration = 0.5;
  const auto drift = [&](const ControllerModel& model) {
    const SimulationResult<double> r = Simulate<double>(model, bs, scenario, sim);
    EXPECT_EQ(r.status, SolverStatus::kOk) << r.message;
    const Eigen::Vector4d x_end = r.solution.Evaluate(sim.duration);
    double d = 0.0;
    for (int j = 0; j < 2; ++j) d = std::max(d, std::abs(x_end(j) - q0(j)));
    return d;
  };
  EXPECT_LT(drift(ControllerModel(plant)), 1e-12);  // τ = g(q): at rest, to round-off
  EXPECT_GT(drift(ControllerModel(blind)), 0.05);   // falls (the weak law pulls it back slowly)
}

// The same arm on its planar pair's closed form (as the study reader builds it):
// at rest on the target without the g(q) term it falls with the textbook
// q̈ = −M⁻¹ g, and a hybrid step from rest ends where the recursive path's does.
// A sign error in the closed form's u(φ) term of g2 fails the first check (and
// FindPlanarPair's own check, which then finds no pair).
TEST(RobotPlant, VerticalArmOnItsPlanarPairMatchesTheRecursivePath) {
  const Eigen::Vector3d gravity(0.0, 0.0, -kG);
  const auto with_pair = [](std::shared_ptr<const UrdfRobot> robot) {
    auto copy = std::make_shared<UrdfRobot>(*robot);
    copy->planar_pair = FindPlanarPair(copy->chain, copy->gravity);
    EXPECT_TRUE(copy->planar_pair);
    return std::shared_ptr<const UrdfRobot>(copy);
  };
  const auto plant_recursive = VerticalArm(gravity), blind_recursive = VerticalArm(Eigen::Vector3d::Zero());
  const auto plant = with_pair(plant_recursive), blind = with_pair(blind_recursive);
  ASSERT_TRUE(plant->planar_pair && plant->planar_pair->gravity);
  ASSERT_TRUE(blind->planar_pair && !blind->planar_pair->gravity);
  const Eigen::Vector2d q0(0.3, -0.7);
  ScenarioOptions scenario = RestingOn(plant, q0);
  ExpectTextbookFall(ClosedLoop<double>(ControllerModel(blind), WeakBackstepping(), scenario), q0);

  // A hybrid step to (1, 0.5) from rest at q0, on both paths.
  ControllerParams<double> hybrid;
  hybrid.type = ControllerType::kHybrid;
  hybrid.T_C = 0.05;
  hybrid.backstepping.k1 = hybrid.backstepping.k2 = Eigen::Vector2d(20.0, 20.0);
  hybrid.pch.KP = Eigen::Vector2d(30.0, 30.0);
  hybrid.pch.KD = Eigen::Vector2d(3.0, 3.0);
  hybrid.pch.a = Eigen::Vector3d(0.5, 0.01, 0.2);
  scenario.reference.target = {1.0, 0.5};
  SimulationOptions sim;
  sim.duration = 0.5;
  sim.integrator.rtol = 1e-10;
  sim.integrator.atol = 1e-12;
  const auto end_state = [&](const std::shared_ptr<const UrdfRobot>& robot) {
    ScenarioOptions s = scenario;
    s.plant.robot = robot;
    const SimulationResult<double> r = Simulate<double>(ControllerModel(robot), hybrid, s, sim);
    EXPECT_EQ(r.status, SolverStatus::kOk) << r.message;
    return Eigen::Vector4d(r.solution.Evaluate(sim.duration));
  };
  const Eigen::Vector4d closed = end_state(plant), recursive = end_state(plant_recursive);
  EXPECT_GT(std::abs(closed(0) - q0(0)), 0.1);  // it moved
  EXPECT_LE((closed - recursive).cwiseAbs().maxCoeff(), 1e-8) << closed.transpose() << " vs " << recursive.transpose();
}

// ∂(IAE of joint 1)/∂(k1_1, KP_1, T_C) of a short hybrid step on the flanged
// SCARA with a payload (gentle gains, so that both laws act), by Jets through
// the robot path, against central differences.
TEST(RobotPlant, JetGradientsThroughTheRobotMatchCentralDifferences) {
  using Jet3 = ceres::Jet<double, 3>;
  const json doc = {
      {"plant", {{"robot", SourcePath("data/robots/scara_flange.urdf")},
                 {"payload", {{"mass", 0.5}, {"com", {0.0, 0.0, 0.02}}, {"link", "tool0"}}}}},
      {"simulation", {{"duration", 0.3}, {"rtol", 1e-9}, {"atol", 1e-12}}},
      {"scenarios", {{{"name", "step"}, {"reference", {{"type", "step"}, {"target", {0.5, -0.4}}}}}}},
      {"controllers", {{{"type", "hybrid"}, {"T_C", 0.02}, {"backstepping", {{"k1", {50, 50}}, {"k2", {100, 100}}}},
                        {"pch", {{"KP", {20, 20}}, {"KD", {2, 2}}, {"a", {0.05, 0.0001, 0.0001}}}}}}}};
  const Study parsed = ParseStudy(doc, "gradient_robot.json");
  ASSERT_TRUE(parsed.plant.robot->planar_pair);
  for (const bool planar : {true, false}) {
    SCOPED_TRACE(planar ? "planar pair" : "recursive");
    const Study study = planar ? parsed : OnTheRecursivePath(parsed);
    const ScenarioOptions& scenario = study.scenarios[0];
    const ControllerParams<double>& base = study.controllers[0].params;
    const auto gain = [](auto& c, int i) -> auto& {
      return i == 0 ? c.backstepping.k1(0) : i == 1 ? c.pch.KP(0) : c.T_C;
    };
    ControllerParams<Jet3> cj = CastGains<Jet3>(base);
    for (int i = 0; i < 3; ++i) gain(cj, i).v[i] = 1.0;
    const SimulationResult<Jet3> jet = Simulate<Jet3>(study.controller_model, cj, scenario, study.simulation);
    ASSERT_EQ(jet.status, SolverStatus::kOk) << jet.message;
    const Jet3 iae = ComputeErrorMetrics(jet, scenario, study.metrics)[0].iae;
    const auto iae_at = [&](const ControllerParams<double>& p) {
      const SimulationResult<double> r = Simulate<double>(study.controller_model, p, scenario, study.simulation);
      EXPECT_EQ(r.status, SolverStatus::kOk) << r.message;
      return ComputeMetrics(ClosedLoop<double>(study.controller_model, p, scenario), r, study.metrics).joints[0].iae;
    };
    for (int i = 0; i < 3; ++i) {
      const double h = 1e-4 * gain(base, i);
      ControllerParams<double> up = base, down = base;
      gain(up, i) += h;
      gain(down, i) -= h;
      const double difference = (iae_at(up) - iae_at(down)) / (2 * h);
      EXPECT_NEAR(iae.v[i], difference, 1e-5 * std::abs(difference)) << "parameter " << i;
      EXPECT_GT(std::abs(difference), 1e-6 * iae.a / gain(base, i)) << "parameter " << i << " hardly matters";
    }
  }
}


// The reader: the robot blocks written back by resolve and read again as the
// same robot; a scenario's payload override; the payload merged by the
// parallel-axis rule (the flange SCARA's second body gains the payload's mass
// and m d² about its old centre of mass); an uncertain payload mass sampled
// into the plant while the controller keeps its model; and bad input at its pointer.
TEST(RobotPlant, ReaderPayloadResolveUncertaintyAndErrors) {
  const std::string file = SourcePath("studies/robots/scara_flange_payload.json");
  const Study study = LoadStudy(file);
  ASSERT_TRUE(study.plant.robot && study.controller_model.robot);
  const Chain& plant = study.plant.robot->chain;
  const Chain& model = study.controller_model.robot->chain;
  ASSERT_EQ(plant.dof(), 2);
  EXPECT_NEAR(plant.bodies[1].mass - model.bodies[1].mass, 0.5, 1e-15);
  EXPECT_EQ(plant.bodies[0].mass, model.bodies[0].mass);
  // Payload at tool0 + (0, 0, 0.03) = (0.25, 0, -0.05 - 0.02 - 0.03) in link 2 (the flange is turned by π about x).
  const Eigen::Vector3d c_payload(0.25, 0.0, -0.1);
  const double m0 = model.bodies[1].mass, m = m0 + 0.5;
  const Eigen::Vector3d c = (m0 * model.bodies[1].com + 0.5 * c_payload) / m;
  EXPECT_LT((plant.bodies[1].com - c).norm(), 1e-14);
  const auto shift = [](double mass, const Eigen::Vector3d& d) {
    return Eigen::Matrix3d(mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
  };
  const Eigen::Matrix3d I = model.bodies[1].inertia + shift(m0, model.bodies[1].com - c) +
                            1e-4 * Eigen::Matrix3d::Identity() + shift(0.5, c_payload - c);
  EXPECT_LT((plant.bodies[1].inertia - I).norm(), 1e-14);

  // resolve writes the blocks back; read again, the same numbers.
  const json resolved = ResolvedDocument(study);
  EXPECT_EQ(resolved["plant"]["robot"], "../../data/robots/scara_flange.urdf");
  EXPECT_EQ(resolved["plant"]["payload"]["link"], "tool0");
  EXPECT_FALSE(resolved["plant"].contains("model"));
  EXPECT_EQ(resolved["controller_model"]["robot"], "../../data/robots/scara_flange.urdf");
  const Study again = ParseStudy(resolved, file);
  EXPECT_EQ(ResolvedJson(again), ResolvedJson(study));
  EXPECT_EQ(again.plant.robot->chain.bodies[1].inertia, plant.bodies[1].inertia);

  // The uncertain payload mass reaches the plant of each sample, not the controller's model.
  ASSERT_TRUE(study.uncertainty);
  EXPECT_EQ(study.uncertainty->parameters[0].path, "/plant/payload/mass");
  const SampleSet samples(study);
  const Study sample = samples.SampleStudy(3, ResolvedJson(study), study.file);
  const double mass = samples.values(3)[0];
  EXPECT_NE(mass, 0.5);
  EXPECT_NEAR(sample.plant.robot->chain.bodies[1].mass, m0 + mass, 1e-14);
  EXPECT_EQ(sample.controller_model.robot->chain.bodies[1].mass, m0);
  EXPECT_NEAR(sample.scenarios[0].plant.robot->chain.bodies[1].mass, m0 + mass, 1e-14);

  // A scenario's override of the payload only keeps the study's robot.
  json doc = ReadJson(file);
  doc.erase("uncertainty");
  doc["scenarios"][0]["plant"] = {{"payload", {{"mass", 2.0}}}};
  const Study heavy = ParseStudy(doc, file);
  EXPECT_NEAR(heavy.scenarios[0].plant.robot->chain.bodies[1].mass, m0 + 2.0, 1e-14);
  EXPECT_NEAR(heavy.plant.robot->chain.bodies[1].mass, m0 + 0.5, 1e-14);

  const auto fails_at = [&](const std::function<void(json&)>& change, const std::string& pointer,
                            const std::string& words) {
    json bad = ReadJson(file);
    change(bad);
    try {
      ParseStudy(bad, file);
      ADD_FAILURE() << "accepted; expected an error at " << pointer;
    } catch (const SpecError& e) {
      EXPECT_EQ(e.pointer(), pointer) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    }
  };
  fails_at([](json& d) { d["plant"]["robot"] = "../../data/robots/planar3.urdf"; d["plant"].erase("payload"); },
           "/plant/robot", "n-joint studies are not yet supported");
  fails_at([](json& d) { d["plant"]["payload"]["link"] = "elbow_cover"; }, "/plant/payload/link", "unknown link");
  fails_at([](json& d) { d["plant"]["payload"]["mass"] = 0; }, "/plant/payload/mass", "positive");
  fails_at([](json& d) { d["plant"]["payload"]["inertia"] = {1, 0, 0, 0.1, 0, 0.1}; }, "/plant/payload/inertia",
           "triangle inequality");
  fails_at([](json& d) { d["plant"]["model"] = "paper"; }, "/plant/robot", "exclude each other");
  fails_at([](json& d) { d["plant"]["robot"] = "missing.urdf"; }, "/plant/robot", "missing.urdf");
  fails_at([](json& d) { d["controller_model"] = {{"gravity", {0, 0, -9.81}}}; }, "/controller_model/gravity",
           "needs a \"robot\"");
  fails_at([](json& d) { d["scenarios"][0]["plant"] = {{"model", "paper"}, {"tip", "tool0"}}; },
           "/scenarios/0/plant/tip", "needs a \"robot\"");
}

// "links": new numbers for a moving link's body (its fixed links merged, before
// the payload), written back by resolve for every moving link, so that
// /plant/links/<name>/mass is an uncertainty target; bad input at its pointer.
TEST(RobotPlant, LinksSetABodysNumbersAndAreUncertaintyTargets) {
  const std::string file = SourcePath("studies/robots/scara_flange_payload.json");
  json doc = ReadJson(file);
  doc["plant"]["links"] = {{"link2", {{"mass", 0.9}, {"com", {0.1, 0.0, -0.01}}}}};
  const Study study = ParseStudy(doc, file);
  const Chain& urdf = study.controller_model.robot->chain;  // the controller keeps the URDF's numbers
  const Chain& plant = study.plant.robot->chain;
  const BodyInertia& link2 = study.plant.robot->link_bodies[1];
  EXPECT_EQ(link2.mass, 0.9);
  EXPECT_EQ(link2.com, Eigen::Vector3d(0.1, 0.0, -0.01));
  EXPECT_EQ(link2.inertia, urdf.bodies[1].inertia);  // not given: the URDF's (flange merged)
  EXPECT_NEAR(plant.bodies[1].mass, 0.9 + 0.5, 1e-15);  // then the payload
  EXPECT_EQ(plant.bodies[0].mass, urdf.bodies[0].mass);
  EXPECT_TRUE(study.plant.robot->planar_pair);

  // resolve writes every moving link's numbers; read again, the same robot.
  const json resolved = ResolvedDocument(study);
  ASSERT_TRUE(resolved["plant"]["links"].contains("link1"));
  EXPECT_EQ(resolved["plant"]["links"]["link2"]["mass"], 0.9);
  EXPECT_EQ(resolved["controller_model"]["links"]["link2"]["mass"].get<double>(), urdf.bodies[1].mass);
  const Study again = ParseStudy(resolved, file);
  EXPECT_EQ(again.plant.robot->chain.bodies[1].inertia, plant.bodies[1].inertia);
  EXPECT_EQ(again.plant.robot->chain.bodies[1].com, plant.bodies[1].com);
  EXPECT_EQ(ResolvedJson(again), ResolvedJson(study));

  // An uncertain link mass reaches the plant of each sample, not the controller's model.
  json uncertain = ReadJson(file);
  uncertain["uncertainty"]["parameters"][0] = {
      {"path", "/plant/links/link1/mass"}, {"distribution", "uniform"}, {"min", 0.8}, {"max", 1.2}};
  const Study u = ParseStudy(uncertain, file);
  const SampleSet samples(u);
  const Study sample = samples.SampleStudy(2, ResolvedJson(u), u.file);
  const double mass = samples.values(2)[0];
  EXPECT_NE(mass, u.plant.robot->chain.bodies[0].mass);
  EXPECT_EQ(sample.plant.robot->chain.bodies[0].mass, mass);
  EXPECT_EQ(sample.controller_model.robot->chain.bodies[0].mass, u.plant.robot->chain.bodies[0].mass);

  const auto fails_at = [&](const json& links, const std::string& pointer, const std::string& words) {
    json bad = ReadJson(file);
    bad["plant"]["links"] = links;
    try {
      ParseStudy(bad, file);
      ADD_FAILURE() << "accepted; expected an error at " << pointer;
    } catch (const SpecError& e) {
      EXPECT_EQ(e.pointer(), pointer) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  fails_at({{"flange", {{"mass", 1.0}}}}, "/plant/links/flange", "unknown link 'flange'");  // merged, not moving
  fails_at({{"link2", {{"mass", 0.0}}}}, "/plant/links/link2/mass", "positive");
  fails_at({{"link2", {{"inertia", {1, 0, 0, 0.1, 0, 0.1}}}}}, "/plant/links/link2/inertia", "triangle inequality");
  fails_at({{"link2", {{"volume", 1.0}}}}, "/plant/links/link2/volume", "volume");
  fails_at(json::array({1}), "/plant/links", "expected an object");
}

// A study and its robot in a folder of their own: <dir>/robots/scara_flange.urdf
// (a copy: a file no other test has read) and <dir>/studies/study.json, the
// flange payload study with every robot path relative to it.
class RobotPlantFiles : public scaratune_test::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    std::filesystem::create_directories(dir_ + "/robots");
    std::filesystem::create_directories(dir_ + "/studies");
    urdf_ = dir_ + "/robots/scara_flange.urdf";
    scaratune_test::WriteText(urdf_, scaratune_test::ReadText(SourcePath("data/robots/scara_flange.urdf")));
    doc_ = ReadJson(SourcePath("studies/robots/scara_flange_payload.json"));
    doc_["plant"]["robot"] = "../robots/scara_flange.urdf";
    doc_["controller_model"]["robot"] = "../robots/scara_flange.urdf";
    study_file_ = dir_ + "/studies/study.json";
  }
  std::string Save() {
    scaratune_test::WriteText(study_file_, doc_.dump(2));
    return study_file_;
  }
  std::string urdf_, study_file_;
  json doc_;
};

// tune writes best_spec.json into the results folder: its robot paths (the
// plant's, a scenario plant's, the controller model's) are rewritten to name
// the same URDF from there, and it loads as the same robots. Without
// RelocatedDocument in WriteTuningOutputs the spec keeps "../robots/..." and
// LoadStudy fails with "cannot open the file". RelocatedDocument keeps an
// absolute path and moves the identification block's paths alike.
TEST_F(RobotPlantFiles, BestSpecFindsTheRobotFromTheResultsFolder) {
  doc_.erase("uncertainty");
  doc_["scenarios"][0]["plant"] = {{"robot", "../robots/scara_flange.urdf"}, {"payload", {{"mass", 1.0}}}};
  doc_["tuning"] = {{"parameters", {{{"path", "/controllers/0/T_C"}, {"lower", 0.01}, {"upper", 1.0}}}},
                    {"objective", {{{"metric", "settling_time"}}}}};
  const Study study = LoadStudy(Save());
  TuningResult result;
  result.baseline.values = result.best.values = {0.25};
  std::string warnings;
  WriteTuningOutputs(study, result, "ok", dir_ + "/results/run", &warnings);
  const std::string best_spec = dir_ + "/results/run/best_spec.json";
  const json written = ReadJson(best_spec);
  EXPECT_EQ(written["plant"]["robot"], "../../robots/scara_flange.urdf");
  EXPECT_EQ(written["controller_model"]["robot"], "../../robots/scara_flange.urdf");
  EXPECT_EQ(written["scenarios"][0]["plant"]["robot"], "../../robots/scara_flange.urdf");
  EXPECT_EQ(written["controllers"][0]["T_C"], 0.25);
  Study again;
  ASSERT_NO_THROW(again = LoadStudy(best_spec));
  EXPECT_EQ(again.plant.robot->chain.bodies[1].inertia, study.plant.robot->chain.bodies[1].inertia);
  EXPECT_EQ(again.scenarios[0].plant.robot->chain.bodies[1].mass, study.scenarios[0].plant.robot->chain.bodies[1].mass);
  EXPECT_EQ(again.controller_model.robot->chain.bodies[1].mass, study.controller_model.robot->chain.bodies[1].mass);

  const json moved = RelocatedDocument(
      {{"plant", {{"robot", urdf_}}}, {"identification", {{"data", "log.csv"}, {"robot", "arm.urdf"}}}},
      "a/b/study.json", "a/c/d/best_spec.json");
  EXPECT_EQ(moved["plant"]["robot"], urdf_);
  EXPECT_EQ(moved["identification"]["data"], "../../b/log.csv");
  EXPECT_EQ(moved["identification"]["robot"], "../../b/arm.urdf");
  EXPECT_EQ(PathBeside("a/c/d/best_spec.json", "../../b/log.csv"), "a/c/d/../../b/log.csv");
}

// The URDF is read once per study: a robustness run of 8 payload samples (each
// sample's document parsed again, each plant with its own payload on a copy of
// the one chain) opens the file once (UrdfFilesRead). Without the study
// reader's cache it opens it 1 + 8 times. A file changed since is read again.
TEST_F(RobotPlantFiles, RobustnessReadsTheUrdfOnce) {
  doc_["uncertainty"]["samples"] = 8;
  doc_["simulation"]["duration"] = 0.05;
  const long before = UrdfFilesRead();
  const Study study = LoadStudy(Save());
  const SampleSet samples(study);
  RobustnessOptions options;
  options.threads = 2;
  const RobustnessResult result = RunRobustness(study, samples, options);
  EXPECT_EQ(UrdfFilesRead() - before, 1);
  ASSERT_EQ(result.runs.size(), 1u);
  ASSERT_EQ(result.runs[0].samples.size(), 8u);
  std::set<double> iae;  // the payloads differ, so do the runs
  for (const SampleOutcome& s : result.runs[0].samples) {
    ASSERT_EQ(s.status, "ok") << s.message;
    iae.insert(s.metrics->joints[1].iae);
  }
  EXPECT_EQ(iae.size(), 8u);

  // The same file with another link mass (another size) is read again.
  std::string text = scaratune_test::ReadText(urdf_);
  const std::string link1_mass = "<mass value=\"1.0\"/>";
  ASSERT_NE(text.find(link1_mass), std::string::npos);
  text.replace(text.find(link1_mass), link1_mass.size(), "<mass value=\"2.125\"/>");
  scaratune_test::WriteText(urdf_, text);
  const Study changed = LoadStudy(study_file_);
  EXPECT_EQ(UrdfFilesRead() - before, 2);
  EXPECT_EQ(changed.controller_model.robot->chain.bodies[0].mass, 2.125);
  EXPECT_EQ(study.controller_model.robot->chain.bodies[0].mass, 1.0);
}

}  // namespace robot_plant_test
}  // namespace scaratune
