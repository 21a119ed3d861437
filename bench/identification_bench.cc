// Inverse-dynamics identification of the six-axis arm (data/robots/ur5_like.urdf)
// on 10,000 samples: issue 29's bar is under 1 s for regressor + QR + WLS.
//
// The log: 10 s at 1 kHz of a finite Fourier series per joint (5 harmonics of
// 0.1 Hz, Swevers et al.'s form), τ by RNEA plus viscous and Coulomb friction
// plus Gaussian noise (0.5 N·m on the big joints, 0.05 on the wrist), q̇ and q̈
// exact (the filter has its own case).
//  - BM_IdentifyInverseDynamics: FindBaseParameters (QR with pivoting of the
//    regressor at random states) + FitBaseParameters (stacked base regressor of
//    the 10,000 samples, an unweighted fit, σ per joint from its residuals, the
//    weighted fit, covariance, condition number): the headline.
//  - BM_FindBaseParameters, BM_FitBaseParameters: the two parts.
//  - BM_DifferentiateLog: the zero-phase Butterworth (order 4, 10 Hz) and
//    differences over the log's 10,000 × 6 positions.
//  - BM_ProjectToPhysical: the log-Cholesky projection of the estimate.
// Times are wall-clock per iteration (the fit is single-threaded); the CPU
// column is the one to compare on a shared machine.
//
// First figures (Release, `build/scaratune_identification_bench
// --benchmark_repetitions=5 --benchmark_report_aggregates_only=true`, a
// 2-core machine shared at load 11-12, so wall ≈ 2.8 × CPU), means:
//   BM_IdentifyInverseDynamics  138 ms CPU, 392 ms wall (48 base parameters,
//                               condition number 655): the issue's bar is 1 s
//   BM_FindBaseParameters       0.61 ms CPU     BM_FitBaseParameters  138 ms CPU
//   BM_DifferentiateLog         0.91 ms CPU     BM_ProjectToPhysical  24 ms CPU
//
// `scaratune_identification_bench --write-log DIR` writes the same log as
// DIR/ur5_log.csv (t, q, tau, dq of the six joints, 17 digits) and a study
// DIR/ur5_identify.json that identifies it, then exits: the log for timing
// the whole command, `time build/scaratune identify DIR/ur5_identify.json --out DIR/out`.
// First figures (Release, 3 runs, the machine at load 3-4 with a build beside
// it): 0.53-0.56 s wall, 0.17-0.26 s user for the command (reading the 3.8 MB
// CSV and the URDF, filter, base parameters, WLS, writing
// identification.json); its wall_time_s (filter to fit) 0.21-0.27 s. 48 base
// parameters from 8800 samples (600 filter-edge samples dropped at each end),
// condition number 711; the issue's bar is 1 s.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>

#include "scaratune/identification/base_parameters.h"
#include "scaratune/identification/filter.h"
#include "scaratune/identification/least_squares.h"
#include "scaratune/identification/physical_consistency.h"
#include "scaratune/model/regressor.h"
#include "scaratune/model/rigid_body_dynamics.h"
#include "scaratune/model/urdf.h"

namespace {

using namespace scaratune;

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);
constexpr int kSamples = 10000;
constexpr double kRate = 1000.0;  // Hz

const Chain& Arm() {
  static const Chain chain = [] {
    Chain c = ReadUrdfChain(std::string(SCARATUNE_SOURCE_DIR) + "/data/robots/ur5_like.urdf");
    for (int j = 0; j < c.dof(); ++j) {
      c.joints[j].damping = j < 3 ? 2.0 : 0.3;
      c.joints[j].friction = j < 3 ? 1.5 : 0.2;
    }
    return c;
  }();
  return chain;
}

struct Log {
  Eigen::VectorXd t;
  IdentificationSamples samples;
};

const Log& ArmLog() {
  static const Log log = [] {
    const Chain& chain = Arm();
    const int n = chain.dof();
    std::mt19937 rng(29);
    std::normal_distribution<double> normal;
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    // q_j(t) = Σ_k (a_jk / (ω_k)) sin(ω_k t) − (b_jk / ω_k) cos(ω_k t), ω_k = 2π 0.1 k.
    Eigen::MatrixXd a(n, 5), b(n, 5);
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < 5; ++k) {
        a(j, k) = 0.5 * uniform(rng);
        b(j, k) = 0.5 * uniform(rng);
      }
    }
    Log out;
    out.t.resize(kSamples);
    IdentificationSamples& s = out.samples;
    s.q.resize(kSamples, n);
    s.dq.resize(kSamples, n);
    s.ddq.resize(kSamples, n);
    s.tau.resize(kSamples, n);
    for (int i = 0; i < kSamples; ++i) {
      const double t = i / kRate;
      out.t(i) = t;
      for (int j = 0; j < n; ++j) {
        double q = 0, dq = 0, ddq = 0;
        for (int k = 0; k < 5; ++k) {
          const double w = 2 * M_PI * 0.1 * (k + 1);
          q += a(j, k) / w * std::sin(w * t) - b(j, k) / w * std::cos(w * t);
          dq += a(j, k) * std::cos(w * t) + b(j, k) * std::sin(w * t);
          ddq += -a(j, k) * w * std::sin(w * t) + b(j, k) * w * std::cos(w * t);
        }
        s.q(i, j) = q;
        s.dq(i, j) = dq;
        s.ddq(i, j) = ddq;
      }
      const JointVector<double> q = s.q.row(i).transpose(), dq = s.dq.row(i).transpose(),
                                ddq = s.ddq.row(i).transpose();
      const JointVector<double> tau = InverseDynamics(chain, q, dq, ddq, kGravity);
      for (int j = 0; j < n; ++j) {
        const double sigma = j < 3 ? 0.5 : 0.05;
        s.tau(i, j) = tau(j) + chain.joints[j].damping * dq(j) + chain.joints[j].friction * std::tanh(dq(j) / 0.01) +
                      sigma * normal(rng);
      }
    }
    return out;
  }();
  return log;
}

void BM_IdentifyInverseDynamics(benchmark::State& state) {
  const Log& log = ArmLog();
  for (auto _ : state) {
    const BaseParameters base = FindBaseParameters(Arm(), kGravity);
    const LeastSquaresResult fit = FitBaseParameters(Arm(), kGravity, RegressorOptions{}, base, log.samples);
    benchmark::DoNotOptimize(fit.estimate.data());
    state.counters["base_parameters"] = base.rank();
    state.counters["condition_number"] = fit.condition_number;
  }
  state.counters["samples"] = kSamples;
}
BENCHMARK(BM_IdentifyInverseDynamics)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FindBaseParameters(benchmark::State& state) {
  for (auto _ : state) {
    const BaseParameters base = FindBaseParameters(Arm(), kGravity);
    benchmark::DoNotOptimize(base.K.data());
  }
}
BENCHMARK(BM_FindBaseParameters)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FitBaseParameters(benchmark::State& state) {
  const Log& log = ArmLog();
  const BaseParameters base = FindBaseParameters(Arm(), kGravity);
  for (auto _ : state) {
    const LeastSquaresResult fit = FitBaseParameters(Arm(), kGravity, RegressorOptions{}, base, log.samples);
    benchmark::DoNotOptimize(fit.estimate.data());
  }
}
BENCHMARK(BM_FitBaseParameters)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DifferentiateLog(benchmark::State& state) {
  const Log& log = ArmLog();
  for (auto _ : state) {
    const FilteredLog filtered = DifferentiateLog(log.t, log.samples.q);
    benchmark::DoNotOptimize(filtered.ddq.data());
  }
}
BENCHMARK(BM_DifferentiateLog)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ProjectToPhysical(benchmark::State& state) {
  const Log& log = ArmLog();
  const BaseParameters base = FindBaseParameters(Arm(), kGravity);
  const LeastSquaresResult fit = FitBaseParameters(Arm(), kGravity, RegressorOptions{}, base, log.samples);
  for (auto _ : state) {
    const PhysicallyConsistentParameters consistent = ProjectToPhysical(Arm(), RegressorOptions{}, base, fit);
    benchmark::DoNotOptimize(consistent.standard.data());
    state.counters["mahalanobis"] = consistent.mahalanobis;
  }
}
BENCHMARK(BM_ProjectToPhysical)->Unit(benchmark::kMillisecond)->UseRealTime();

// --write-log DIR: the log above as CSV, and a study that identifies it.
int WriteLog(const std::string& dir) {
  const Log& log = ArmLog();
  const int n = Arm().dof();
  std::ofstream csv(dir + "/ur5_log.csv");
  csv << "t";
  for (const char* kind : {"q", "tau", "dq"}) {
    for (int j = 1; j <= n; ++j) csv << "," << kind << j;
  }
  csv << "\n";
  char text[32];
  for (int i = 0; i < kSamples; ++i) {
    std::snprintf(text, sizeof text, "%.17g", log.t(i));
    csv << text;
    for (const Eigen::MatrixXd* m : {&log.samples.q, &log.samples.tau, &log.samples.dq}) {
      for (int j = 0; j < n; ++j) {
        std::snprintf(text, sizeof text, ",%.17g", (*m)(i, j));
        csv << text;
      }
    }
    csv << "\n";
  }
  std::ofstream study(dir + "/ur5_identify.json");
  study << R"({"name": "ur5_identify", "scenarios": [{"name": "s", "reference": {"type": "step"}}],
  "controllers": [{"type": "backstepping"}],
  "identification": {"data": "ur5_log.csv", "robot": ")"
        << SCARATUNE_SOURCE_DIR << R"(/data/robots/ur5_like.urdf", "filter": {"cutoff_hz": 10}}}
)";
  return csv && study ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--write-log") == 0) return WriteLog(argv[2]);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
