// Cost regression checks: a stored value passes within its tolerance and
// fails beyond it; the recorder writes what the simulator computes.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "scaratune/evaluation/regress.h"
#include "scaratune/study/spec.h"

namespace scaratune {
namespace regress_test {

using nlohmann::json;

class RegressTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/regress_test_" + std::to_string(::getpid());
    std::filesystem::create_directories(dir_);
    spec_ = dir_ + "/spec.json";
    std::ofstream(spec_) << R"({"version": 1, "name": "r",
      "simulation": {"duration": 0.5, "output_step": 1e-3},
      "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 1]}}],
      "controllers": [{"name": "bs", "type": "backstepping", "k1": [20, 30], "k2": [50, 80]}]})";
    study_ = LoadStudy(spec_);
    runs_ = SimulateStudy(study_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // The recorded file, with one expectation's value replaced.
  std::string WriteWith(const std::string& metric, int joint, double factor, double rtol, double atol) {
    json doc = RecordRegression(study_, runs_, "spec.json", rtol, atol, "test");
    for (json& e : doc["cases"][0]["expect"]) {
      if (e["metric"] == metric && e["joint"] == joint) e["value"] = e["value"].get<double>() * factor;
    }
    const std::string path = dir_ + "/regression.json";
    std::ofstream(path) << doc.dump(2);
    return path;
  }

  static long Misses(const std::vector<RegressionRow>& rows) {
    long n = 0;
    for (const auto& r : rows) n += r.pass ? 0 : 1;
    return n;
  }

  std::string dir_, spec_;
  Study study_;
  std::vector<RunRecord> runs_;
};

TEST_F(RegressTest, RecordedFilePassesAsItIs) {
  const auto rows = RunRegression(LoadRegressionFile(WriteWith("iae", 1, 1.0, 0.0, 0.0)));
  // The simulation is deterministic: the same binary reproduces every value exactly.
  EXPECT_EQ(Misses(rows), 0);
  EXPECT_EQ(rows.size(), 23u);  // 11 metrics per joint (no disturbance) and control_energy
}

TEST_F(RegressTest, PerturbationWithinTolerancePasses) {
  // iae·(1 + 0.5e-3) differs by 0.5e-3·iae < rtol·|value| = 1e-3·1.0005·iae.
  const auto rows = RunRegression(LoadRegressionFile(WriteWith("iae", 1, 1.0 + 0.5e-3, 1e-3, 0.0)));
  EXPECT_EQ(Misses(rows), 0);
}

TEST_F(RegressTest, PerturbationBeyondToleranceFails) {
  // iae·(1 + 2e-3) differs by 2e-3·iae > 1e-3·|value|: exactly that one value misses.
  const auto rows = RunRegression(LoadRegressionFile(WriteWith("iae", 1, 1.0 + 2e-3, 1e-3, 0.0)));
  ASSERT_EQ(Misses(rows), 1);
  for (const auto& r : rows) {
    if (!r.pass) {
      EXPECT_EQ(r.expectation.metric, "iae");
      EXPECT_EQ(r.expectation.joint, 1);
    }
  }
}

TEST_F(RegressTest, AbsoluteToleranceCoversSmallValues) {
  // settling_time of joint 2 shifted by 1e-9 s passes with atol 1e-8, fails with atol 1e-10.
  json doc = RecordRegression(study_, runs_, "spec.json", 0.0, 1e-8, "test");
  for (json& e : doc["cases"][0]["expect"]) {
    if (e["metric"] == "settling_time" && e["joint"] == 2) e["value"] = e["value"].get<double>() + 1e-9;
  }
  const std::string path = dir_ + "/abs.json";
  std::ofstream(path) << doc.dump(2);
  EXPECT_EQ(Misses(RunRegression(LoadRegressionFile(path))), 0);
  doc["tolerances"]["atol"] = 1e-10;
  std::ofstream(path) << doc.dump(2);
  EXPECT_EQ(Misses(RunRegression(LoadRegressionFile(path))), 1);
}

TEST_F(RegressTest, NullMustStayNull) {
  // Overshoot is a number; expecting null must miss. Disturbance metrics are absent here.
  json doc = RecordRegression(study_, runs_, "spec.json", 1e-6, 1e-9, "test");
  for (json& e : doc["cases"][0]["expect"]) {
    if (e["metric"] == "overshoot" && e["joint"] == 1) e["value"] = nullptr;
  }
  const std::string path = dir_ + "/null.json";
  std::ofstream(path) << doc.dump(2);
  EXPECT_EQ(Misses(RunRegression(LoadRegressionFile(path))), 1);
}

// With the runs of the 100x tightened study, each entry stores its drift
// |value − tight value| and gets atol = factor·drift (at least the file's atol).
TEST_F(RegressTest, DriftSetsEachEntrysAbsoluteTolerance) {
  const Study tight = TightenedStudy(study_, 100.0);
  EXPECT_EQ(tight.simulation.integrator.rtol, study_.simulation.integrator.rtol / 100.0);
  EXPECT_EQ(tight.simulation.integrator.atol, study_.simulation.integrator.atol / 100.0);
  const std::vector<RunRecord> tight_runs = SimulateStudy(tight);
  const json doc = RecordRegression(study_, runs_, "spec.json", 1e-6, 1e-300, "test", &tight_runs, 10.0);
  int moved = 0;
  for (const json& e : doc["cases"][0]["expect"]) {
    SCOPED_TRACE(e.dump());
    const std::string metric = e["metric"].get<std::string>();
    const int joint = e["joint"].is_null() ? 0 : e["joint"].get<int>() - 1;
    const std::optional<double> v = MetricValue(*runs_[0].metrics, metric, joint);
    const std::optional<double> vt = MetricValue(*tight_runs[0].metrics, metric, joint);
    ASSERT_EQ(v.has_value(), vt.has_value());
    if (!v) {
      EXPECT_FALSE(e.contains("drift"));
      continue;
    }
    ASSERT_TRUE(e.contains("drift"));
    EXPECT_EQ(e["drift"].get<double>(), std::abs(*v - *vt));
    EXPECT_GE(e["atol"].get<double>(), 10.0 * std::abs(*v - *vt));
    if (metric == "torque_reversals") {  // one sign change over the run
      EXPECT_EQ(e["atol"].get<double>(), std::max(10.0 * std::abs(*v - *vt), 1.0 / study_.simulation.duration));
    } else {
      EXPECT_LE(e["atol"].get<double>(), std::max(10.0 * std::abs(*v - *vt), 1e-12));  // round-off floors ≤ 1e-12 (overshoot, %)
    }
    moved += *v != *vt;
  }
  EXPECT_GT(moved, 5);  // the tighter run really differs
  const std::string path = dir_ + "/drift.json";
  std::ofstream(path) << doc.dump(2);
  EXPECT_EQ(Misses(RunRegression(LoadRegressionFile(path))), 0);
}

// torque_reversals counts reversals of more than the metric's band (metrics.h), a
// number a tolerance-sized change of the solution does not move: every shipped
// entry's atol is at most one count over its run, 1/T, and with its rtol part
// (1e-6 of the value) the tolerance admits a change of one count, never two.
TEST(RegressionFiles, TorqueReversalTolerancesAreAtMostOneCount) {
  int entries = 0;
  for (const auto& f : std::filesystem::directory_iterator(std::string(SCARATUNE_SOURCE_DIR) + "/data/regression")) {
    if (f.path().extension() != ".json") continue;
    const RegressionFile file = LoadRegressionFile(f.path().string());
    for (const RegressionCase& c : file.cases) {
      const double duration = LoadStudy(c.spec_path).simulation.duration;
      for (const RegressionExpectation& e : c.expect) {
        if (e.metric != "torque_reversals" || !e.value) continue;
        ++entries;
        EXPECT_LE(e.atol, 1.0 / duration * (1 + 1e-12))
            << f.path().filename() << ": " << e.scenario << " x " << e.controller << " joint " << e.joint;
        EXPECT_LT(e.atol + e.rtol * *e.value, 2.0 / duration) << f.path().filename() << ": " << e.scenario;
      }
    }
  }
  EXPECT_EQ(entries, 46);
}

TEST_F(RegressTest, BadFilesAreSpecErrorsWithPointers) {
  const std::string path = dir_ + "/bad.json";
  std::ofstream(path) << R"({"cases": [{"spec": "spec.json", "expect": [{"scenario": "step", "controller": "bs",
      "metric": "iae", "joint": 3, "value": 1}]}]})";
  try {
    LoadRegressionFile(path);
    FAIL() << "joint 3 accepted";
  } catch (const SpecError& e) {
    EXPECT_EQ(e.pointer(), "/cases/0/expect/0/joint");
  }
  std::ofstream(path) << R"({"cases": [{"spec": "spec.json", "expect": [{"scenario": "nope", "controller": "bs",
      "metric": "iae", "joint": 1, "value": 1}]}]})";
  try {
    RunRegression(LoadRegressionFile(path));
    FAIL() << "unknown scenario accepted";
  } catch (const SpecError& e) {
    EXPECT_EQ(e.pointer(), "/cases/0/expect/0/scenario");
  }
}

}  // namespace regress_test
}  // namespace scaratune
