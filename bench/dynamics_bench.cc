// M(q) and C(q, q̇) q̇ + g(q) of the six-axis arm (data/robots/ur5_like.urdf):
// ours (rigid_body_dynamics.h, double, fixed-size storage) against Orocos KDL's
// ChainDynParam for the same quantities (JntToMass + JntToCoriolis +
// JntToGravity) on the same chain. Issue 28's target: ours ≤ 0.5× KDL's time.
//
//  - BM_Ours_MassMatrix_BiasForces: MassMatrix + BiasForces (two calls).
//  - BM_Ours_Fused: MassMatrixAndBiasForces (one set of joint transforms).
//  - BM_Kdl_ChainDynParam: KDL's three calls.
//  - BM_Interleaved: ours (two calls) and KDL timed in alternation, a block of
//    64 states each per iteration, so that a slow spell of a shared machine
//    weighs on both alike; counters ours_ns, kdl_ns, ratio (the headline).
//  - BM_Ours_Jet12: ours in ceres::Jet<double, 12> (for scale, no KDL twin).
// Every case cycles through the same 64 random states. Times are CPU time.
//
// And the paper's SCARA through the URDF path (issue 28's target: within 1.2×
// of the hand-coded path): BM_ScaraPaths simulates studies/paper/
// methods_step_consistent.json's three controllers (one study evaluation) with
// the hand-coded consistent model, with data/robots/paper_scara.urdf as plant
// and controller model (its planar-pair closed form, model/planar_pair.h), and
// with that robot on the recursive algorithms (the pair taken away), in
// alternation; counters hand_ms, urdf_ms, recursive_ms and the ratios to hand.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <ctime>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <ceres/jet.h>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>

#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"
#include "scaratune/model/urdf_robot.h"
#include "scaratune/simulation/simulator.h"
#include "scaratune/study/spec.h"

namespace {

using namespace scaratune;

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);
constexpr int kStates = 64;

double CpuNanoseconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e9 * static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec);
}

const Chain& Arm() {
  static const Chain chain = ReadUrdfChain(std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/ur5_like.urdf");
  return chain;
}

// The same chain in KDL: per joint a segment whose joint turns about the axis
// through the origin, tip at the body frame, the body's (merged) inertia.
KDL::Chain ToKdl(const Chain& chain) {
  KDL::Chain out;
  for (int i = 0; i < chain.dof(); ++i) {
    const ChainJoint& j = chain.joints[i];
    const BodyInertia& b = chain.bodies[i];
    const Eigen::Matrix3d& R = j.origin_rotation;
    const KDL::Frame F(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)),
                       KDL::Vector(j.origin_translation(0), j.origin_translation(1), j.origin_translation(2)));
    const KDL::Vector axis(j.axis(0), j.axis(1), j.axis(2));
    const KDL::Joint joint(j.name, F.p, F.M * axis,
                           j.type == JointType::kRevolute ? KDL::Joint::RotAxis : KDL::Joint::TransAxis);
    const Eigen::Matrix3d& I = b.inertia;
    const KDL::RigidBodyInertia inertia(b.mass, KDL::Vector(b.com(0), b.com(1), b.com(2)),
                                        KDL::RotationalInertia(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)));
    out.addSegment(KDL::Segment(b.link, joint, F, inertia));
  }
  return out;
}

struct States {
  std::vector<JointVector<double>> q, dq;
  std::vector<KDL::JntArray> kq, kdq;
};

const States& RandomStates() {
  static const States states = [] {
    States s;
    std::mt19937 rng(2024);
    std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-2.0, 2.0);
    for (int k = 0; k < kStates; ++k) {
      JointVector<double> q(6), dq(6);
      KDL::JntArray kq(6), kdq(6);
      for (int i = 0; i < 6; ++i) {
        kq(i) = q(i) = angle(rng);
        kdq(i) = dq(i) = rate(rng);
      }
      s.q.push_back(q);
      s.dq.push_back(dq);
      s.kq.push_back(kq);
      s.kdq.push_back(kdq);
    }
    return s;
  }();
  return states;
}

class KdlDynamics {
 public:
  KdlDynamics() : chain_(ToKdl(Arm())), dynamics_(chain_, KDL::Vector(kGravity(0), kGravity(1), kGravity(2))) {}
  void Compute(const KDL::JntArray& q, const KDL::JntArray& dq) {
    dynamics_.JntToMass(q, H_);
    dynamics_.JntToCoriolis(q, dq, coriolis_);
    dynamics_.JntToGravity(q, gravity_);
    benchmark::DoNotOptimize(H_.data.data());
    benchmark::DoNotOptimize(coriolis_.data.data());
    benchmark::DoNotOptimize(gravity_.data.data());
  }

 private:
  KDL::Chain chain_;
  KDL::ChainDynParam dynamics_;
  KDL::JntSpaceInertiaMatrix H_{6};
  KDL::JntArray coriolis_{6}, gravity_{6};
};

void OursTwoCalls(const Chain& chain, const JointVector<double>& q, const JointVector<double>& dq) {
  JointMatrix<double> M = MassMatrix(chain, q);
  JointVector<double> b = BiasForces(chain, q, dq, kGravity);
  benchmark::DoNotOptimize(M.data());
  benchmark::DoNotOptimize(b.data());
}

void BM_Ours_MassMatrix_BiasForces(benchmark::State& state) {
  const Chain& chain = Arm();
  const States& s = RandomStates();
  int k = 0;
  for (auto _ : state) {
    OursTwoCalls(chain, s.q[k], s.dq[k]);
    k = (k + 1) % kStates;
  }
}

void BM_Ours_Fused(benchmark::State& state) {
  const Chain& chain = Arm();
  const States& s = RandomStates();
  JointMatrix<double> M(6, 6);
  JointVector<double> b(6);
  int k = 0;
  for (auto _ : state) {
    MassMatrixAndBiasForces(chain, s.q[k], s.dq[k], kGravity, &M, &b);
    benchmark::DoNotOptimize(M.data());
    benchmark::DoNotOptimize(b.data());
    k = (k + 1) % kStates;
  }
}

void BM_Kdl_ChainDynParam(benchmark::State& state) {
  KdlDynamics kdl;
  const States& s = RandomStates();
  int k = 0;
  for (auto _ : state) {
    kdl.Compute(s.kq[k], s.kdq[k]);
    k = (k + 1) % kStates;
  }
}

void BM_Interleaved(benchmark::State& state) {
  const Chain& chain = Arm();
  KdlDynamics kdl;
  const States& s = RandomStates();
  double ours = 0.0, theirs = 0.0;
  for (auto _ : state) {
    const double t0 = CpuNanoseconds();
    for (int k = 0; k < kStates; ++k) OursTwoCalls(chain, s.q[k], s.dq[k]);
    const double t1 = CpuNanoseconds();
    for (int k = 0; k < kStates; ++k) kdl.Compute(s.kq[k], s.kdq[k]);
    theirs += CpuNanoseconds() - t1;
    ours += t1 - t0;
  }
  const double calls = static_cast<double>(state.iterations()) * kStates;
  state.counters["ours_ns"] = ours / calls;
  state.counters["kdl_ns"] = theirs / calls;
  state.counters["ratio"] = ours / theirs;
}

void BM_Ours_Jet12(benchmark::State& state) {
  using Jet = ceres::Jet<double, 12>;
  const Chain& chain = Arm();
  const States& s = RandomStates();
  std::vector<JointVector<Jet>> q, dq;
  for (int k = 0; k < kStates; ++k) {
    JointVector<Jet> qj(6), dqj(6);
    for (int i = 0; i < 6; ++i) {
      qj(i) = Jet(s.q[k](i), i);
      dqj(i) = Jet(s.dq[k](i), 6 + i);
    }
    q.push_back(qj);
    dq.push_back(dqj);
  }
  JointMatrix<Jet> M(6, 6);
  JointVector<Jet> b(6);
  int k = 0;
  for (auto _ : state) {
    MassMatrixAndBiasForces(chain, q[k], dq[k], kGravity, &M, &b);
    benchmark::DoNotOptimize(M.data());
    benchmark::DoNotOptimize(b.data());
    k = (k + 1) % kStates;
  }
}

// One evaluation of the study: each controller's simulation of its one scenario.
void SimulateStudy(const Study& study) {
  for (const ControllerSpec& controller : study.controllers) {
    const SimulationResult<double> r =
        Simulate<double>(study.controller_model, controller.params, study.scenarios[0], study.simulation);
    if (r.status != SolverStatus::kOk) std::fprintf(stderr, "dynamics_bench: %s\n", r.message.c_str());
    benchmark::DoNotOptimize(r.t_stop);
  }
}

void BM_ScaraPaths(benchmark::State& state) {
  const std::string file = std::string(SCARATUNE_SOURCE_DIR) + "/studies/paper/methods_step_consistent.json";
  const Study hand = LoadStudy(file);
  nlohmann::json doc = ResolvedDocument(hand);
  doc["plant"] = {{"robot", "../../data/robots/paper_scara.urdf"}};
  doc.erase("controller_model");
  const Study urdf = ParseStudy(doc, file);
  if (!urdf.plant.robot->planar_pair) state.SkipWithError("paper_scara.urdf has no planar pair");
  Study recursive = urdf;
  auto robot = std::make_shared<UrdfRobot>(*urdf.plant.robot);
  robot->planar_pair.reset();
  recursive.plant.robot = recursive.controller_model.robot = robot;
  for (ScenarioOptions& scenario : recursive.scenarios) scenario.plant.robot = robot;
  double hand_ns = 0.0, urdf_ns = 0.0, recursive_ns = 0.0;
  for (auto _ : state) {
    const double t0 = CpuNanoseconds();
    SimulateStudy(hand);
    const double t1 = CpuNanoseconds();
    SimulateStudy(urdf);
    const double t2 = CpuNanoseconds();
    SimulateStudy(recursive);
    const double t3 = CpuNanoseconds();
    hand_ns += t1 - t0;
    urdf_ns += t2 - t1;
    recursive_ns += t3 - t2;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["hand_ms"] = 1e-6 * hand_ns / n;
  state.counters["urdf_ms"] = 1e-6 * urdf_ns / n;
  state.counters["recursive_ms"] = 1e-6 * recursive_ns / n;
  state.counters["urdf_ratio"] = urdf_ns / hand_ns;
  state.counters["recursive_ratio"] = recursive_ns / hand_ns;
}

// Keeps the median (or the only) CPU time and counters per benchmark.
std::map<std::string, double>& Results() {
  static std::map<std::string, double> results;
  return results;
}

class Summary : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (r.run_type == Run::RT_Aggregate && !median) continue;
      const std::string name = r.run_name.function_name;
      if (median || !Results().count(name)) {
        Results()[name] = r.GetAdjustedCPUTime();
        for (const auto& counter : r.counters) Results()[name + ":" + counter.first] = counter.second;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

void PrintSummary() {
  const auto get = [](const std::string& name) {
    const auto it = Results().find(name);
    return it == Results().end() ? 0.0 : it->second;
  };
  const double ours = get("BM_Ours_MassMatrix_BiasForces"), fused = get("BM_Ours_Fused"),
               kdl = get("BM_Kdl_ChainDynParam");
  std::printf("\nM and C dq + g, six-axis arm (ur5_like.urdf), CPU time per state:\n");
  if (kdl > 0.0) {
    std::printf("  ours, MassMatrix + BiasForces   %8.1f ns   %.3f x KDL\n", ours, ours / kdl);
    std::printf("  ours, MassMatrixAndBiasForces   %8.1f ns   %.3f x KDL\n", fused, fused / kdl);
    std::printf("  KDL ChainDynParam (3 calls)     %8.1f ns\n", kdl);
  }
  if (get("BM_Interleaved:ratio") > 0.0) {
    std::printf("  interleaved: ours %.1f ns, KDL %.1f ns, ratio %.3f (target <= 0.5)\n",
                get("BM_Interleaved:ours_ns"), get("BM_Interleaved:kdl_ns"), get("BM_Interleaved:ratio"));
  }
  if (get("BM_ScaraPaths:urdf_ratio") > 0.0) {
    std::printf("\nThe paper's SCARA, methods_step_consistent (3 simulations), CPU time per study:\n");
    std::printf("  hand-coded consistent model       %8.3f ms\n", get("BM_ScaraPaths:hand_ms"));
    std::printf("  paper_scara.urdf, planar pair     %8.3f ms   %.3f x hand-coded (target <= 1.2)\n",
                get("BM_ScaraPaths:urdf_ms"), get("BM_ScaraPaths:urdf_ratio"));
    std::printf("  paper_scara.urdf, recursive       %8.3f ms   %.3f x hand-coded\n", get("BM_ScaraPaths:recursive_ms"),
                get("BM_ScaraPaths:recursive_ratio"));
  }
}

}  // namespace

BENCHMARK(BM_Ours_MassMatrix_BiasForces);
BENCHMARK(BM_Ours_Fused);
BENCHMARK(BM_Kdl_ChainDynParam);
BENCHMARK(BM_Interleaved)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Ours_Jet12);
BENCHMARK(BM_ScaraPaths)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  Summary reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  PrintSummary();
  benchmark::Shutdown();
  return 0;
}
