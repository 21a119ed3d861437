// Robustness runs (robustness.h) and their report (robustness_report.h): a
// metric that is a known monotone function of an uncertain load has that
// function's quantiles; results do not depend on the number of threads; the
// CLI writes the documented files and rejects a study without the block.
#include "scaratune/evaluation/robustness.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "scaratune/outputs/robustness_report.h"
#include "scaratune/uncertainty/statistics.h"
#include "settled_error.h"
#include "test_util.h"

namespace scaratune {
namespace robustness_test {

using nlohmann::json;

using scaratune_test::SettledError;

json LoadStudy(long samples, const char* sampling) {
  json doc = json::parse(R"({
    "simulation": {"duration": 0.5, "rtol": 1e-10, "atol": 1e-13},
    "scenarios": [{"name": "load", "reference": {"type": "step", "target": [1, 1]},
                   "disturbances": [{"joint": 1, "start": 0, "torque": 1.0}]}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [100, 100], "k2": [1000, 1000]}],
    "uncertainty": {"seed": 3, "parameters": [
      {"path": "/scenarios/0/disturbances/0/torque", "distribution": "uniform", "min": 0.5, "max": 1.5}]}})");
  doc["uncertainty"]["samples"] = samples;
  doc["uncertainty"]["sampling"] = sampling;
  return doc;
}

TEST(Robustness, SteadyStateErrorUnderAUniformLoadHasTheMappedQuantiles) {
  const long n = 100;
  const Study study = ParseStudy(LoadStudy(n, "lhs"), "load.json");
  const SampleSet samples(study);
  const RobustnessResult result = RunRobustness(study, samples, RobustnessOptions{});
  const json doc = RobustnessJson(study, samples, result);
  ASSERT_EQ(doc["runs"].size(), 1u);
  const json& run = doc["runs"][0];
  EXPECT_EQ(run["failures"]["total"], 0);
  const Eigen::Vector2d qd(1.0, 1.0);
  for (int j = 0; j < 2; ++j) {
    const json& s = run["statistics"]["steady_state_error"][j];
    ASSERT_EQ(s["count"], n);
    // The error is monotone in d, so its p-quantile is the error at d's p-quantile
    // 0.5 + p. LHS puts the i-th smallest unit value in [i/N, (i+1)/N), so a
    // type-7 sample quantile is within 2/N of p: 2/N · |de/dd| in the metric.
    const double slope = std::abs(SettledError(1.5, 1e5, qd)(j) - SettledError(0.5, 1e5, qd)(j));
    const double tol = 2.0 / n * slope + 1e-9;
    for (const auto& [key, p] : {std::pair<const char*, double>{"p5", 0.05}, {"p50", 0.5}, {"p95", 0.95}}) {
      EXPECT_NEAR(s[key].get<double>(), std::abs(SettledError(0.5 + p, 1e5, qd)(j)), tol) << key << " joint " << j + 1;
    }
    EXPECT_NEAR(s["min"].get<double>(), std::abs(SettledError(0.5, 1e5, qd)(j)), slope / n + 1e-9);
    EXPECT_NEAR(s["max"].get<double>(), std::abs(SettledError(1.5, 1e5, qd)(j)), slope / n + 1e-9);
  }
  // The load drives the error: rank correlation 1 on joint 1 (monotone), SRC near 1 (affine to 1e-3).
  bool found = false;
  for (const json& e : run["sensitivity"]) {
    if (e["metric"] == "steady_state_error" && e["joint"] == 1) {
      found = true;
      EXPECT_NEAR(e["spearman"].get<double>(), 1.0, 1e-12);
      EXPECT_NEAR(e["src"].get<double>(), 1.0, 1e-3);
    }
  }
  EXPECT_TRUE(found);
}

TEST(Robustness, LhsEstimatesTheMeanWithLessSpreadThanRandomSampling) {
  // Mean steady-state error of joint 1 over N = 16 samples, for 20 seeds each.
  std::map<std::string, std::vector<double>> means;
  for (const char* plan : {"lhs", "random"}) {
    for (int seed = 1; seed <= 20; ++seed) {
      json doc = LoadStudy(16, plan);
      doc["uncertainty"]["seed"] = seed;
      doc["simulation"]["rtol"] = 1e-7;
      const Study study = ParseStudy(doc, "load.json");
      const SampleSet samples(study);
      const json r = RobustnessJson(study, samples, RunRobustness(study, samples, RobustnessOptions{}));
      means[plan].push_back(r["runs"][0]["statistics"]["steady_state_error"][0]["mean"].get<double>());
    }
  }
  const double sd_lhs = Summarize(means["lhs"]).std, sd_random = Summarize(means["random"]).std;
  const auto shown = [](double v) {
    std::ostringstream out;
    out.precision(3);
    out << v;
    return out.str();
  };
  RecordProperty("sd_lhs", shown(sd_lhs));
  RecordProperty("sd_random", shown(sd_random));
  // For a near-affine metric LHS's error is O(N^-3/2) against random's N^-1/2.
  EXPECT_LT(sd_lhs, 0.2 * sd_random) << "lhs " << sd_lhs << ", random " << sd_random;
}

json NoisyStudy() {
  return json::parse(R"({
    "simulation": {"duration": 0.3},
    "scenarios": [{"name": "s", "reference": {"type": "step"}, "sample_time": 0.001, "torque_limit": 20,
                   "sensor": {"noise_std": [2e-5, 2e-5], "resolution": [4.8e-5, 4.8e-5], "velocity": "difference",
                              "seed": 5}}],
    "controllers": [{"name": "slow", "type": "backstepping", "k1": [20, 20], "k2": [50, 50]},
                    {"name": "h", "type": "hybrid", "backstepping": {"k1": [20, 20], "k2": [50, 50]},
                     "pch": {"KP": [2, 2], "KD": [0.5, 0.5], "a": [0.07, 0.03, 0.03]}}],
    "uncertainty": {"samples": 6, "sampling": "sobol", "seed": 9, "parameters": [
      {"path": "/plant/inertia_scale", "distribution": "normal", "mean": 1.0, "std": 0.1, "lower": 0.8, "upper": 1.2},
      {"path": "/scenarios/0/sensor/noise_std/0", "distribution": "uniform", "min": 0, "max": 1e-4}]}})");
}

TEST(Robustness, SameSamplesAndResultsOnOneAndTwoThreads) {
  const Study study = ParseStudy(NoisyStudy(), "noisy.json");
  const SampleSet samples(study);
  RobustnessOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const RobustnessResult a = RunRobustness(study, samples, one);
  const RobustnessResult b = RunRobustness(study, samples, two);
  const std::string csv = SamplesCsv(study, samples, a);
  EXPECT_EQ(csv, SamplesCsv(study, samples, b));
  // Noise keyed by the sample: two samples never see the same noise.
  ASSERT_TRUE(a.runs[0].samples[0].metrics && a.runs[0].samples[1].metrics);
  EXPECT_NE(a.runs[0].samples[0].metrics->joints[0].iae, a.runs[0].samples[1].metrics->joints[0].iae);
  EXPECT_EQ(scaratune_test::Lines(csv).size(), 1 + 6 * 2u);
}

class RobustnessCli : public scaratune_test::CliTest {};

TEST_F(RobustnessCli, WritesTheDocumentedFilesAndComparesTwoResults) {
  Write("noisy.json", NoisyStudy().dump(2));
  const scaratune_test::CliResult r = Run("robustness noisy.json --out out --threads 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const json doc = json::parse(scaratune_test::ReadText(dir_ + "/out/robustness.json"));
  for (const char* key : {"name", "samples", "sampling", "seed", "parameters", "runs", "provenance"}) {
    EXPECT_TRUE(doc.contains(key)) << key;
  }
  EXPECT_EQ(doc["parameters"], json::array({"/plant/inertia_scale", "/scenarios/0/sensor/noise_std/0"}));
  const json& run = doc["runs"][0];
  for (const char* key : {"scenario", "controller", "failures", "failure_rate", "constraint_yield", "statistics", "sensitivity"}) {
    EXPECT_TRUE(run.contains(key)) << key;
  }
  for (const char* key : {"mean", "std", "min", "p5", "p50", "p95", "max"}) {
    EXPECT_TRUE(run["statistics"]["iae"][0].contains(key)) << key;
    EXPECT_TRUE(run["statistics"]["control_energy"].contains(key)) << key;
  }
  const std::string header = scaratune_test::Lines(scaratune_test::ReadText(dir_ + "/out/samples.csv"))[0];
  EXPECT_EQ(header.rfind("sample,scenario,controller,status,/plant/inertia_scale,/scenarios/0/sensor/noise_std/0,rise_time_1,rise_time_2,", 0), 0u) << header;
  EXPECT_NE(header.find(",control_energy"), std::string::npos);
  // The same samples on one thread: the same files but for the wall time.
  ASSERT_EQ(Run("robustness noisy.json --out out1 --threads 1").code, 0);
  EXPECT_EQ(scaratune_test::ReadText(dir_ + "/out/samples.csv"), scaratune_test::ReadText(dir_ + "/out1/samples.csv"));
  const scaratune_test::CliResult c = Run("compare out/robustness.json out1/robustness.json --out cmp");
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_NE(c.out.find("p95"), std::string::npos) << c.out;
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/cmp/compare.json"));
  // One result and one study: an error.
  EXPECT_EQ(Run("compare out/robustness.json noisy.json").code, 2);
}

TEST_F(RobustnessCli, BadInputExitsTwoNamingThePointer) {
  json doc = NoisyStudy();
  doc.erase("uncertainty");
  Write("plain.json", doc.dump());
  scaratune_test::CliResult r = Run("robustness plain.json --out out");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("plain.json: /uncertainty"), std::string::npos) << r.err;
  doc = NoisyStudy();
  doc["uncertainty"]["parameters"][0]["path"] = "/controllers/1/T_C";
  Write("gain.json", doc.dump());
  r = Run("robustness gain.json --out out");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("gain.json: /uncertainty/parameters/0/path"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/out"));
  Write("noisy.json", NoisyStudy().dump());
  EXPECT_EQ(Run("robustness noisy.json --out out --threads -1").code, 2);
  EXPECT_EQ(Run("robustness noisy.json --out out --max-samples 0").code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/out"));
  ASSERT_EQ(Run("robustness noisy.json --out small --max-samples 2").code, 0);
  EXPECT_EQ(json::parse(scaratune_test::ReadText(dir_ + "/small/robustness.json"))["samples"], 2);
  EXPECT_EQ(Run("simulate noisy.json --out out --threads x").code, 2);
}

}  // namespace robustness_test
}  // namespace scaratune
