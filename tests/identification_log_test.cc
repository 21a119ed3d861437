// The identification log of `simulate` (outputs/identification_log.h): its
// samples against the dense solution and the backstepping law's closed form
// (paper Eq. (21)), the sensor's noise against its sigma, quantisation, the
// controller's own readings (delay included), the CSV text, and the log
// block's located errors.
#include "scaratune/outputs/identification_log.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/runs.h"
#include "scaratune/study/spec.h"

namespace scaratune {
namespace identification_log_test {

using nlohmann::json;

// Paper Eq. (21), written out here (not the library's BacksteppingTorque):
// tau = M(q)(-k2 e2 + d/dt x2d) + C(q, dq) dq, e1 = q - qd, x2d = -k1 e1 + dqd,
// e2 = dq - x2d; then the torque limit.
Eigen::Vector2d Eq21(const Study& study, const ScenarioOptions& s, const ControllerParams<double>& c, double t,
                     const Eigen::Vector2d& q, const Eigen::Vector2d& dq) {
  const ModelTerms<double> terms = EvaluateModel<double>(study.controller_model, q, dq);
  const ReferenceSample ref = EvaluateReference(s.reference, t);
  Eigen::Vector2d tau;
  for (int j = 0; j < 2; ++j) {
    const double k1 = c.backstepping.k1(j), k2 = c.backstepping.k2(j);
    const double x2d = -k1 * (q(j) - ref.qd(j)) + ref.dqd(j);
    const double dx2d = -k1 * (dq(j) - ref.dqd(j)) + ref.ddqd(j);
    tau(j) = -k2 * (dq(j) - x2d) + dx2d;
  }
  tau = terms.M * tau + terms.C * dq;
  for (int j = 0; j < 2; ++j) {
    if (s.actuator.torque_limit) {
      const double limit = (*s.actuator.torque_limit)[j];
      tau(j) = std::clamp(tau(j), -limit, limit);
    }
  }
  return tau;
}

// A soft backstepping controller tracking a cosine for `duration` s, with the
// scenario's extra fields `scenario` and the log block `log`.
Study LogStudy(const std::string& scenario, const std::string& log, double duration = 0.2) {
  return ParseStudy(json::parse(R"({"name": "log_test", "simulation": {"duration": )" + std::to_string(duration) +
                                R"(, "output_step": 0.01},
    "scenarios": [{"name": "track", "reference": {"type": "cosine"}, "torque_limit": [1.5, 0.2])" + scenario + R"(}],
    "controllers": [{"type": "backstepping", "name": "bs", "k1": 20, "k2": 400}],
    "log": )" + log + "}"),
                    "log_test.json");
}

struct Logged {
  Study study;
  RunRecord run;
  IdentificationLog log;
};

Logged Simulate(const Study& study) {
  Logged out{study, SimulateStudy(study).at(0), {}};
  EXPECT_EQ(out.run.result.status, SolverStatus::kOk);
  out.log = SampleIdentificationLog(study, *study.log, out.run);
  return out;
}

TEST(IdentificationLog, WithoutSensorTheTrueStateAndTheSaturatedLawOnTheGrid) {
  const Logged l = Simulate(LogStudy("", R"({"rate": 1000})"));
  const ScenarioOptions& s = l.study.scenarios[0];
  ASSERT_EQ(l.log.t.size(), 201u);  // 0, 1 ms, ..., 0.2 s
  int saturated = 0, free = 0;
  for (std::size_t i = 0; i < l.log.t.size(); ++i) {
    const double t = l.log.t[i];
    EXPECT_EQ(t, static_cast<double>(i) / 1000.0);
    const Eigen::Vector4d x = l.run.result.solution.Evaluate(t);
    EXPECT_EQ(l.log.q[i], x.head<2>()) << t;
    EXPECT_EQ(l.log.dq[i], x.tail<2>()) << t;
    const Eigen::Vector2d tau = Eq21(l.study, s, l.study.controllers[0].params, t, x.head<2>(), x.tail<2>());
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(l.log.tau[i](j), tau(j), 1e-12 * (1.0 + std::abs(tau(j)))) << "t " << t << " joint " << j + 1;
      (std::abs(tau(j)) == (*s.actuator.torque_limit)[j] ? saturated : free) += 1;
    }
  }
  EXPECT_GT(saturated, 10);  // both branches of the limit (joint 2 at its limit, joint 1 within)
  EXPECT_GT(free, 10);
}

TEST(IdentificationLog, AZeroSensorLogsTheTrueStateBitForBit) {
  const Logged l = Simulate(LogStudy(R"(, "sample_time": 0.001, "sensor": {"noise_std": 0})", R"({"rate": 500})"));
  ASSERT_EQ(l.log.t.size(), 101u);  // every second sample instant
  for (std::size_t i = 0; i < l.log.t.size(); ++i) {
    EXPECT_EQ(l.log.t[i], static_cast<double>(2 * i) * 0.001);
    const Eigen::Vector4d x = l.run.result.solution.Evaluate(l.log.t[i]);
    EXPECT_EQ(l.log.q[i], x.head<2>());
    EXPECT_EQ(l.log.dq[i], x.tail<2>());
  }
}

// The residual of the logged angle against the true one is the sensor's
// noise: over N = 2001 samples its mean has sd sigma/sqrt(N) and its sample
// standard deviation a relative sd 1/sqrt(2N) = 0.016; bounds of 5 sd.
TEST(IdentificationLog, NoiseResidualHasTheSensorsSigma) {
  const double sigma[2] = {1e-3, 2e-3}, sigma_v[2] = {0.01, 0.03};
  const Logged l = Simulate(LogStudy(
      R"(, "sample_time": 0.001, "sensor": {"noise_std": [0.001, 0.002], "velocity_noise_std": [0.01, 0.03], "seed": 5})",
      R"({"rate": 1000})", 2.0));
  const std::size_t n = l.log.t.size();
  ASSERT_EQ(n, 2001u);
  for (int c = 0; c < 4; ++c) {
    const double sd = c < 2 ? sigma[c] : sigma_v[c - 2];
    double sum = 0.0, sq = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector4d x = l.run.result.solution.Evaluate(l.log.t[i]);
      const double r = (c < 2 ? l.log.q[i](c) : l.log.dq[i](c - 2)) - x(c);
      sum += r;
      sq += r * r;
    }
    const double mean = sum / n, s = std::sqrt((sq - n * mean * mean) / (n - 1));
    EXPECT_NEAR(mean, 0.0, 5.0 * sd / std::sqrt(n)) << "channel " << c;
    EXPECT_NEAR(s / sd, 1.0, 5.0 / std::sqrt(2.0 * n)) << "channel " << c;
  }
}

// The logged reading is the one the controller got: the held torque from
// instant k on is the law at the reading of instant k - delay (the log's time
// stamp is the instant of measurement, so the delay shows as this shift).
TEST(IdentificationLog, TheControllerActedOnTheLoggedReadingsDelayIncluded) {
  for (const int delay : {0, 3}) {
    SCOPED_TRACE("delay " + std::to_string(delay));
    const Logged l = Simulate(LogStudy(R"(, "sample_time": 0.001, "sensor": {"noise_std": 0.002, "delay": )" +
                                           std::to_string(delay) + R"(, "seed": 9})",
                                       R"({"rate": 1000})"));
    const ScenarioOptions& s = l.study.scenarios[0];
    for (std::size_t k = 0; k + 1 < l.log.t.size(); ++k) {
      const std::size_t read = k < static_cast<std::size_t>(delay) ? 0 : k - delay;
      const Eigen::Vector2d tau =
          Eq21(l.study, s, l.study.controllers[0].params, l.log.t[k], l.log.q[read], l.log.dq[read]);
      for (int j = 0; j < 2; ++j) EXPECT_NEAR(l.log.tau[k](j), tau(j), 1e-12 * (1.0 + std::abs(tau(j)))) << k;
    }
  }
}

TEST(IdentificationLog, QuantisedAnglesAreWholeStepsWithinHalfAStep) {
  const double r = 1e-3;
  const Logged l = Simulate(LogStudy(R"(, "sample_time": 0.001, "sensor": {"resolution": 0.001})", R"({"rate": 1000})"));
  for (std::size_t i = 0; i < l.log.t.size(); ++i) {
    const Eigen::Vector4d x = l.run.result.solution.Evaluate(l.log.t[i]);
    for (int j = 0; j < 2; ++j) {
      const double steps = l.log.q[i](j) / r;
      EXPECT_NEAR(steps, std::round(steps), 1e-9) << i;
      EXPECT_LE(std::abs(l.log.q[i](j) - x(j)), 0.5 * r * (1.0 + 1e-9)) << i;
    }
  }
}

TEST(IdentificationLog, CsvHasTheIdentificationColumnsAndRoundTrips) {
  IdentificationLog log;
  log.t = {0.0, 0.001};
  log.q = {Eigen::Vector2d(0.1, 1.0 / 3.0), Eigen::Vector2d(-2.5e-7, 3.0)};
  log.tau = {Eigen::Vector2d(0.3, -0.2), Eigen::Vector2d(1e300, 0.0)};
  log.dq = {Eigen::Vector2d(7.0, 8.0), Eigen::Vector2d(9.0, -1.0 / 7.0)};
  EXPECT_EQ(IdentificationLogCsv(log, false).substr(0, 18), "t,q1,q2,tau1,tau2\n");
  std::istringstream in(IdentificationLogCsv(log, true));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,q1,q2,tau1,tau2,dq1,dq2");
  for (std::size_t k = 0; k < 2; ++k) {
    ASSERT_TRUE(std::getline(in, line));
    std::istringstream row(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(row, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    const std::vector<double> want = {log.t[k],     log.q[k](0),  log.q[k](1), log.tau[k](0),
                                      log.tau[k](1), log.dq[k](0), log.dq[k](1)};
    EXPECT_EQ(v, want) << line;  // exact: shortest round-trip decimals
  }
  EXPECT_FALSE(std::getline(in, line));
}

TEST(IdentificationLog, TheLogBlockResolvesAndReadsBack) {
  const Study study = LogStudy("", R"({"rate": 250, "dq": false})");
  const json resolved = ResolvedDocument(study);
  EXPECT_EQ(resolved.at("log"), json::parse(R"({"rate": 250.0, "dq": false})"));
  const Study again = ParseStudy(resolved, "resolved.json");
  ASSERT_TRUE(again.log);
  EXPECT_EQ(again.log->rate, 250.0);
  EXPECT_FALSE(again.log->dq);
  std::string error, field;
  EXPECT_TRUE(study.IsValid(&error, &field)) << error;
  Study changed = study;
  changed.log->rate = -1.0;
  EXPECT_FALSE(changed.IsValid(&error, &field));
  EXPECT_EQ(field, "log/rate");
}

struct BadLog {
  const char* scenario;
  const char* log;
  const char* says;
};

TEST(IdentificationLog, BadLogBlocksNameTheFileAndPointer) {
  const BadLog cases[] = {
      {"", R"({"rate": 0})", "expected a positive number of samples per second, got 0"},
      {"", R"({"rate": -5})", "got -5"},
      {"", R"({"rate": "fast"})", "expected a"},
      {"", R"({"rate": null})", "missing"},
      {"", R"({"dq": true})", "missing"},
      // A sensor read every 1 ms: 1/rate must be 1, 2, 3, ... ms.
      {R"(, "sample_time": 0.001, "sensor": {"noise_std": 0.001})", R"({"rate": 300})", "whole number"},
      {R"(, "sample_time": 0.001, "sensor": {"noise_std": 0.001})", R"({"rate": 2000})", "whole number"},
  };
  for (const BadLog& c : cases) {
    SCOPED_TRACE(c.log);
    try {
      LogStudy(c.scenario, c.log);
      ADD_FAILURE() << "accepted";
    } catch (const SpecError& e) {
      EXPECT_EQ(e.file(), "log_test.json");
      EXPECT_EQ(e.pointer(), "/log/rate");
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
    }
  }
  for (const char* bad : {R"({"rate": 1000, "dq": 1})", R"({"rate": 1000, "every": 2})"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(LogStudy("", bad), SpecError);
  }
}

}  // namespace identification_log_test
}  // namespace scaratune
