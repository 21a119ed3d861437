// The one metric table (metrics.h) and the field lists of SolverStats and
// CostResult: every field through every codec that stores or reports it
// (summary JSON, journal JSON and text, the MPI wire format, regression
// files, the robustness CSV, the values of Jets), each with a value of its
// own, so that a codec that drops or swaps a field fails here; and the
// versions of the journal and wire formats.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <ceres/jet.h>

#include "scaratune/evaluation/journal.h"
#include "scaratune/evaluation/record_codec.h"
#include "scaratune/evaluation/regress.h"
#include "scaratune/outputs/robustness_report.h"
#include "scaratune/study/spec.h"
#include "scaratune/uncertainty/uncertainty.h"
#include "test_util.h"

namespace scaratune {
namespace metric_table_test {

namespace fs = std::filesystem;
using nlohmann::json;

// Row i's value on joint j: distinct over rows and joints, and exact in
// every text form (shortest round trip, %.10g).
double Distinct(std::size_t i, int j) { return 1.0 + static_cast<double>(i) + 0.25 * (j + 1); }

// Every metric at its distinct value; with `nulls`, the nullable ones null.
RunMetrics Planted(bool nulls = false) {
  RunMetrics m;
  m.has_disturbance = true;
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    const MetricField<double>& f = kMetricTable<double>[i];
    for (int j = 0; j < (f.per_joint() ? 2 : 1); ++j) {
      f.Set(&m, j, nulls && f.is_nullable() ? std::nullopt : std::optional<double>(Distinct(i, j)));
    }
  }
  return m;
}

// A tuning candidate's run: only some metrics computed.
RunMetrics PlantedSubset() {
  RunMetrics m = Planted(true);
  m.has_disturbance = false;
  m.computed = MetricSet();
  for (const char* name : {"itae", "recovery_time", "control_energy"}) m.computed.Add(name);
  return m;
}

void ExpectSameMetrics(const RunMetrics& want, const RunMetrics& got, const std::string& codec) {
  for (const MetricField<double>& f : kMetricTable<double>) {
    for (int j = 0; j < (f.per_joint() ? 2 : 1); ++j) {
      EXPECT_EQ(f.Of(got, j), f.Of(want, j)) << codec << ": " << f.name << ", joint " << j + 1;
    }
  }
  EXPECT_EQ(got.has_disturbance, want.has_disturbance) << codec;
  EXPECT_TRUE(got.computed == want.computed) << codec;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("metric_table_test_" + std::to_string(::getpid()) + "_" +
                                                 ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

// The study the regression and robustness codecs name their runs by.
Study SmallStudy() {
  return ParseStudy(json::parse(R"({
    "simulation": {"duration": 0.5},
    "scenarios": [{"name": "load", "reference": {"type": "step", "target": [1, 1]},
                   "disturbances": [{"joint": 1, "start": 0.1, "torque": 1.0}]}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [100, 100], "k2": [1000, 1000]}],
    "uncertainty": {"seed": 3, "samples": 2, "parameters": [
      {"path": "/scenarios/0/disturbances/0/torque", "distribution": "uniform", "min": 0.5, "max": 1.5}]}})"),
                    "small.json");
}

TEST(MetricTable, HoldsTheMetricsOfJournalFormat2InTheirOrder) {
  // The names, order and kinds journal formats 2 and 3 and wire formats 1 and 2 store (metrics.h's
  // definitions; the second of each changed torque_reversals' definition only); a metric added
  // since comes after them.
  const std::vector<std::string> names = {"rise_time",     "settling_time",       "overshoot",
                                          "steady_state_error", "max_abs_error", "iae",
                                          "ise",           "itae",                "peak_torque",
                                          "saturation_fraction", "torque_reversals", "peak_deviation",
                                          "recovery_time", "iae_after",           "control_energy"};
  ASSERT_GE(kMetricCount, names.size());
  if (JournalFormatVersion() <= 3) EXPECT_EQ(kMetricCount, names.size());
  const std::set<std::string> nullable = {"rise_time", "settling_time", "overshoot", "peak_deviation", "recovery_time",
                                          "iae_after"};
  for (std::size_t i = 0; i < names.size(); ++i) {
    const MetricField<double>& f = kMetricTable<double>[i];
    EXPECT_EQ(f.name, names[i]);
    EXPECT_EQ(f.is_nullable(), nullable.count(f.name) == 1) << f.name;
    EXPECT_EQ(f.per_joint(), f.name != std::string("control_energy")) << f.name;
    EXPECT_EQ(MetricIndex(f.name), i);
    EXPECT_TRUE(IsMetricName(f.name));
    EXPECT_STREQ(MetricUnit(f.name), f.unit);
  }
  for (std::size_t i = 0; i < 14; ++i) EXPECT_EQ(JointMetricNames()[i], names[i]);
  EXPECT_FALSE(IsMetricName("failure_rate"));
  EXPECT_EQ(MetricIndex("nope"), kMetricCount);
  EXPECT_EQ(MetricNameList().find("rise_time, settling_time"), 0u);
  EXPECT_STREQ(MetricUnit("torque_reversals"), "1/s");
  EXPECT_STREQ(MetricUnit("control_energy"), "N²·m²·s");
}

TEST(MetricTable, EveryRowReachesItsOwnMember) {
  const RunMetrics m = Planted();
  std::set<double> seen;
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    const MetricField<double>& f = kMetricTable<double>[i];
    for (int j = 0; j < (f.per_joint() ? 2 : 1); ++j) {
      EXPECT_EQ(MetricValue(m, f.name, j), Distinct(i, j)) << f.name << ", joint " << j + 1;
      seen.insert(*MetricValue(m, f.name, j));
    }
  }
  EXPECT_EQ(seen.size(), 2 * kJointMetricCount + (kMetricCount - kJointMetricCount));  // no two rows share a member
  // The members by their names, independently of the table.
  EXPECT_EQ(m.joints[1].torque_reversals, Distinct(MetricIndex("torque_reversals"), 1));
  EXPECT_EQ(m.joints[0].rise_time, Distinct(MetricIndex("rise_time"), 0));
  EXPECT_EQ(m.control_energy, Distinct(MetricIndex("control_energy"), 0));
  const RunMetrics subset = PlantedSubset();
  EXPECT_EQ(MetricValue(subset, "itae", 0), Distinct(MetricIndex("itae"), 0));
  EXPECT_EQ(MetricValue(subset, "iae", 0), std::nullopt);  // not computed
}

TEST(MetricTable, JournalJsonRoundTripsEveryMetric) {
  for (const RunMetrics& m : {Planted(), Planted(true), PlantedSubset()}) {
    ExpectSameMetrics(m, RunMetricsFromJournal(json::parse(JournalJson(m).dump())), "journal JSON");
  }
}

TEST(MetricTable, JournalTextRoundTripsEveryMetric) {
  CostResult r;
  r.metrics[{0, 1}] = Planted();
  r.metrics[{1, 0}] = Planted(true);
  r.metrics[{2, 0}] = PlantedSubset();
  const std::string text = JournalText(r);
  EXPECT_EQ(text, JournalJson(r).dump());  // the same document, in the same key order
  const CostResult back = CostResultFromJournal(json::parse(text));
  ASSERT_EQ(back.metrics.size(), 3u);
  for (const auto& [run, m] : r.metrics) ExpectSameMetrics(m, back.metrics.at(run), "journal text");
}

RunRecord PlantedRecord(const RunMetrics& m) {
  RunRecord r;
  r.result.status = SolverStatus::kMaxSteps;
  r.result.t_stop = 0.375;
  r.result.message = "step budget spent";
  long count = 11;
  for (const SolverStatsField& f : kSolverStatsFields) r.result.stats.*f.member = count++;
  r.metrics = m;
  r.rejection = "a reason";
  r.sample_rejected = true;
  r.cancelled = false;
  return r;
}

TEST(MetricTable, WireFormatRoundTripsEveryMetricAndCounter) {
  const std::vector<RunRecord> records = {PlantedRecord(Planted()), PlantedRecord(Planted(true)),
                                          PlantedRecord(PlantedSubset())};
  std::string bytes;
  internal::ByteWriter w(&bytes);
  for (const RunRecord& r : records) internal::PutRecord(r, &w);
  RunRecord failed = PlantedRecord(Planted());
  failed.metrics.reset();
  failed.cancelled = true;
  internal::PutRecord(failed, &w);
  w.Put<std::uint32_t>(0xfeedu);  // what follows the records must still be where it was

  internal::ByteReader in(bytes);
  for (const RunRecord& want : records) {
    RunRecord got;
    internal::GetRecord(&in, &got);
    EXPECT_EQ(got.result.status, want.result.status);
    EXPECT_EQ(got.result.t_stop, want.result.t_stop);
    EXPECT_EQ(got.result.message, want.result.message);
    for (const SolverStatsField& f : kSolverStatsFields) {
      EXPECT_EQ(got.result.stats.*f.member, want.result.stats.*f.member) << f.name;
    }
    EXPECT_EQ(got.result.stats.accepted_steps, 11);  // by name, independently of the list
    EXPECT_EQ(got.result.stats.lu_decompositions, 15);
    ASSERT_TRUE(got.metrics);
    ExpectSameMetrics(*want.metrics, *got.metrics, "wire format");
    EXPECT_EQ(got.rejection, want.rejection);
    EXPECT_EQ(got.sample_rejected, want.sample_rejected);
    EXPECT_EQ(got.cancelled, want.cancelled);
  }
  RunRecord got;
  internal::GetRecord(&in, &got);
  EXPECT_FALSE(got.metrics);
  EXPECT_TRUE(got.cancelled);
  EXPECT_EQ(in.Get<std::uint32_t>(), 0xfeedu);
  EXPECT_THROW(in.Get<std::uint8_t>(), std::runtime_error);  // nothing left
}

TEST(MetricTable, WireFormatRefusesARecordOfAnotherVersion) {
  std::string bytes;
  internal::ByteWriter w(&bytes);
  internal::PutRecord(PlantedRecord(Planted()), &w);
  const std::uint32_t version = internal::RecordWireVersion();
  std::uint32_t written = 0;
  std::memcpy(&written, bytes.data(), sizeof(written));
  EXPECT_EQ(written, version);  // the record starts with it
  const std::uint32_t other = version + 1;
  std::memcpy(bytes.data(), &other, sizeof(other));
  internal::ByteReader in(bytes);
  RunRecord r;
  try {
    internal::GetRecord(&in, &r);
    ADD_FAILURE() << "a record of another wire format was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("wire format " + std::to_string(other) + ", this scaratune reads format " +
                                         std::to_string(version)),
              std::string::npos)
        << e.what();
  }
}

TEST(MetricTable, SummaryJsonHasEveryMetric) {
  const json doc = ToJson(Planted());
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    const MetricField<double>& f = kMetricTable<double>[i];
    if (!f.per_joint()) {
      EXPECT_EQ(doc.at(f.name), Distinct(i, 0)) << f.name;
      continue;
    }
    for (int j = 0; j < 2; ++j) EXPECT_EQ(doc["joints"][j].at(f.name), Distinct(i, j)) << f.name << ", joint " << j + 1;
  }
  // Null where null; the metrics after a disturbance only where iae_after is there.
  const json nulls = ToJson(Planted(true));
  for (const MetricField<double>& f : kMetricTable<double>) {
    if (!f.per_joint() || !f.is_nullable()) continue;
    for (int j = 0; j < 2; ++j) {
      if (f.disturbance_only()) {
        EXPECT_FALSE(nulls["joints"][j].contains(f.name)) << f.name;
      } else {
        EXPECT_TRUE(nulls["joints"][j].at(f.name).is_null()) << f.name;
      }
    }
  }
  // Only the computed ones.
  const json subset = ToJson(PlantedSubset());
  EXPECT_EQ(subset.at("control_energy"), Distinct(MetricIndex("control_energy"), 0));
  EXPECT_EQ(subset["joints"][0].size(), 1u);
  EXPECT_EQ(subset["joints"][0].at("itae"), Distinct(MetricIndex("itae"), 0));
}

TEST(MetricTable, SummaryJsonHasEveryCounter) {
  SolverStats s;
  long count = 21;
  for (const SolverStatsField& f : kSolverStatsFields) s.*f.member = count++;
  const json doc = ToJson(s);
  EXPECT_EQ(doc.size(), 5u);
  count = 21;
  for (const char* name :
       {"accepted_steps", "rejected_steps", "rhs_evaluations", "jacobian_evaluations", "lu_decompositions"}) {
    EXPECT_EQ(doc.at(name), count++) << name;
  }
}

TEST(MetricTable, RegressionFileHasEveryMetric) {
  const Study study = SmallStudy();
  std::vector<RunRecord> runs(1);
  runs[0].metrics = Planted();
  const json doc = RecordRegression(study, runs, "small.json", 1e-6, 1e-9, "test");
  EXPECT_EQ(doc["cases"][0]["expect"].size(), 2 * kJointMetricCount + (kMetricCount - kJointMetricCount));
  const TempDir dir;
  scaratune_test::WriteText(dir / "regression.json", doc.dump(2));
  const RegressionFile file = LoadRegressionFile(dir / "regression.json");
  ASSERT_EQ(file.cases.size(), 1u);
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    const MetricField<double>& f = kMetricTable<double>[i];
    for (int j = 0; j < (f.per_joint() ? 2 : 1); ++j) {
      const int joint = f.per_joint() ? j + 1 : 0;
      int found = 0;
      for (const RegressionExpectation& x : file.cases[0].expect) {
        if (x.metric != f.name || x.joint != joint) continue;
        ++found;
        EXPECT_EQ(x.value, Distinct(i, j)) << f.name << ", joint " << joint;
        EXPECT_EQ(x.scenario, "load");
        EXPECT_EQ(x.controller, "bs");
      }
      EXPECT_EQ(found, 1) << f.name << ", joint " << joint;
    }
  }
}

TEST(MetricTable, RobustnessCsvHasEveryMetric) {
  const Study study = SmallStudy();
  const SampleSet samples(study);
  RobustnessResult result;
  result.runs.resize(1);
  result.runs[0].samples.resize(samples.size());
  for (SampleOutcome& s : result.runs[0].samples) s.metrics = Planted();
  const std::vector<std::string> lines = scaratune_test::Lines(SamplesCsv(study, samples, result));
  ASSERT_EQ(lines.size(), 1 + samples.size());
  const auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) out.push_back(cell);
    return out;
  };
  const std::vector<std::string> header = cells(lines[0]), row = cells(lines[1]);
  ASSERT_EQ(header.size(), row.size());
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    const MetricField<double>& f = kMetricTable<double>[i];
    for (int j = 0; j < (f.per_joint() ? 2 : 1); ++j) {
      const std::string column = f.per_joint() ? std::string(f.name) + "_" + std::to_string(j + 1) : f.name;
      const auto at = std::find(header.begin(), header.end(), column);
      ASSERT_NE(at, header.end()) << column;
      EXPECT_EQ(std::stod(row[static_cast<std::size_t>(at - header.begin())]), Distinct(i, j)) << column;
    }
  }
}

TEST(MetricTable, ValuesOfJetsTakeEveryMetric) {
  using Jet = ceres::Jet<double, 2>;
  RunMetricsOf<Jet> jets;
  jets.has_disturbance = true;
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    const MetricField<Jet>& f = kMetricTable<Jet>[i];
    for (int j = 0; j < (f.per_joint() ? 2 : 1); ++j) f.Set(&jets, j, Jet(Distinct(i, j), j));
  }
  ExpectSameMetrics(Planted(), ValuesOf(jets), "values of Jets");
}

TEST(MetricTable, GradientsAreThoseOfTheDifferentiableRows) {
  // The metrics ComputeErrorMetrics, ControlEnergy and PeakTorque differentiate (metrics.h), of
  // those of journal format 2; the two others have none.
  const std::set<std::string> differentiable = {
      "rise_time", "settling_time",  "overshoot",     "steady_state_error", "max_abs_error",
      "iae",       "ise",            "itae",          "peak_torque",        "peak_deviation",
      "recovery_time", "iae_after",  "control_energy"};
  for (const char* name : {"saturation_fraction", "torque_reversals"}) EXPECT_FALSE(FindMetric(name)->differentiable());
  for (const MetricField<double>& f : kMetricTable<double>) {
    if (differentiable.count(f.name)) EXPECT_TRUE(f.differentiable()) << f.name;
    EXPECT_EQ(WhyNoGradient(f.name, ReferenceType::kStep).empty(), f.differentiable()) << f.name;
    const bool on_cosine = f.differentiable() && !f.step_only();
    EXPECT_EQ(WhyNoGradient(f.name, ReferenceType::kCosine).empty(), on_cosine) << f.name;
  }
  EXPECT_EQ(WhyNoGradient("torque_reversals", ReferenceType::kStep),
            "torque_reversals is piecewise constant or counts events: it has no useful gradient");
  EXPECT_EQ(WhyNoGradient("overshoot", ReferenceType::kCosine), "overshoot has a gradient only on a step reference");
  EXPECT_EQ(WhyNoGradient("nope", ReferenceType::kStep), "\"nope\" has no gradient");
}

// A cost result with every field set to a value of its own.
CostResult PlantedCost() {
  CostResult r;
  r.cost = 0.5;
  r.objective_terms = {1.5, 2.5};
  r.constraint_values = {-3.5};
  r.feasible = false;
  r.failed = true;
  r.failure = "diverged \"here\"";
  r.failure_kind = "diverged";
  r.metrics[{0, 1}] = Planted();
  r.uncertain_values = {4.5, std::nullopt};
  r.failed_samples = 7;
  r.gradient = CostGradient{{5.5, 6.5}, {{7.5, 8.5}, {9.5, 10.5}}, {{11.5, 12.5}}, "a kink"};
  return r;
}

// Field by field, by name (independently of kCostResultFields).
void ExpectSameCost(const CostResult& want, const CostResult& got, const std::string& codec) {
  EXPECT_EQ(got.cost, want.cost) << codec;
  EXPECT_EQ(got.objective_terms, want.objective_terms) << codec;
  EXPECT_EQ(got.constraint_values, want.constraint_values) << codec;
  EXPECT_EQ(got.feasible, want.feasible) << codec;
  EXPECT_EQ(got.failed, want.failed) << codec;
  EXPECT_EQ(got.failure, want.failure) << codec;
  EXPECT_EQ(got.failure_kind, want.failure_kind) << codec;
  ASSERT_EQ(got.metrics.size(), want.metrics.size()) << codec;
  for (const auto& [run, m] : want.metrics) ExpectSameMetrics(m, got.metrics.at(run), codec);
  EXPECT_EQ(got.uncertain_values, want.uncertain_values) << codec;
  EXPECT_EQ(got.failed_samples, want.failed_samples) << codec;
  ASSERT_EQ(got.gradient.has_value(), want.gradient.has_value()) << codec;
  if (want.gradient) {
    EXPECT_EQ(got.gradient->cost, want.gradient->cost) << codec;
    EXPECT_EQ(got.gradient->objective_terms, want.gradient->objective_terms) << codec;
    EXPECT_EQ(got.gradient->constraint_values, want.gradient->constraint_values) << codec;
    EXPECT_EQ(got.gradient->not_differentiable, want.gradient->not_differentiable) << codec;
  }
}

TEST(CostResultFields, JournalRoundTripsEveryField) {
  EXPECT_EQ(std::tuple_size_v<std::decay_t<decltype(kCostResultFields)>>, 11u);
  EXPECT_EQ(std::tuple_size_v<std::decay_t<decltype(kCostGradientFields)>>, 4u);
  CostResult plain = PlantedCost();  // without the optional parts
  plain.gradient.reset();
  plain.uncertain_values.clear();
  plain.failed_samples = 0;
  for (const CostResult& r : {PlantedCost(), plain}) {
    const json doc = JournalJson(r);
    EXPECT_EQ(doc.size(), r.gradient ? 11u : 8u);
    ExpectSameCost(r, CostResultFromJournal(json::parse(doc.dump())), "journal JSON");
    const std::string text = JournalText(r);
    EXPECT_EQ(text, doc.dump());
    ExpectSameCost(r, CostResultFromJournal(json::parse(text)), "journal text");
  }
}

TEST(CostResultFields, UncertaintyFieldsComeAsAGroup) {
  json doc = JournalJson(PlantedCost());
  doc.erase("failed_samples");
  EXPECT_THROW(CostResultFromJournal(doc), JournalError);
}

TEST(JournalVersion, FieldFingerprintsSeeNamesOrderAndFlags) {
  struct S {
    double a, b;
  };
  constexpr auto ab = std::make_tuple(MakeField("a", &S::a), MakeField("b", &S::b));
  constexpr auto ba = std::make_tuple(MakeField("b", &S::b), MakeField("a", &S::a));
  constexpr auto ac = std::make_tuple(MakeField("a", &S::a), MakeField("c", &S::b));
  constexpr auto ab1 = std::make_tuple(MakeField("a", &S::a), MakeField("b", &S::b, 1));
  static_assert(FieldsFingerprint(ab) != FieldsFingerprint(ba));
  static_assert(FieldsFingerprint(ab) != FieldsFingerprint(ac));
  static_assert(FieldsFingerprint(ab) != FieldsFingerprint(ab1));
  static_assert(FieldsInKeyOrder(ab) && !FieldsInKeyOrder(ba));
  static_assert(MetricTableFingerprint() != MetricTableFingerprint(FnvText("x")));
  SUCCEED();
}

// A row's revision (a changed definition) is part of the fingerprint, so the
// formats that store the values need a new version: torque_reversals' band
// (issue 27) made journal format 3 and wire format 2.
TEST(JournalVersion, ARevisedDefinitionChangesTheTableFingerprint) {
  std::uint64_t without_revisions = kFnvOffset;
  for (const MetricField<double>& f : kMetricTable<double>) {
    without_revisions = FnvByte(FnvText(f.name, without_revisions), !f.per_joint() ? 'r' : f.is_nullable() ? 'n' : 'v');
  }
  EXPECT_EQ(FindMetric("torque_reversals")->revision, 2);
  EXPECT_NE(MetricTableFingerprint(), without_revisions);
  EXPECT_GE(JournalFormatVersion(), 3);
  EXPECT_GE(internal::RecordWireVersion(), 2u);
}

TEST(JournalVersion, AFreshJournalHasItsFormatInTheHeader) {
  const TempDir dir;
  { Journal journal(dir / "journal.jsonl", "tune", "abc", false, nullptr); }
  EXPECT_GE(JournalFormatVersion(), 2);
  EXPECT_EQ(Slurp(dir / "journal.jsonl"), "{\"command\":\"tune\",\"scaratune_journal\":" +
                                              std::to_string(JournalFormatVersion()) + ",\"study\":\"abc\"}\n");
}

TEST(JournalVersion, AnOlderJournalIsRefusedWithWhatChanged) {
  const TempDir dir;
  const std::string path = dir / "journal.jsonl";
  scaratune_test::WriteText(path, "{\"command\":\"tune\",\"scaratune_journal\":1,\"study\":\"abc\"}\n");
  try {
    Journal journal(path, "tune", "abc", true, nullptr);
    ADD_FAILURE() << "a journal of format 1 was resumed";
  } catch (const JournalError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + " line 1: journal format 1 (an older scaratune's, without what came since: metrics "
                                "carry saturation_fraction and torque_reversals",
                         0),
              0u)
        << what;
    EXPECT_NE(what.find("), this scaratune reads format " + std::to_string(JournalFormatVersion()) +
                        "; run without --resume to start afresh"),
              std::string::npos)
        << what;
  }
  const std::string newer = std::to_string(JournalFormatVersion() + 1);
  scaratune_test::WriteText(path, "{\"command\":\"tune\",\"scaratune_journal\":" + newer + ",\"study\":\"abc\"}\n");
  try {
    Journal journal(path, "tune", "abc", true, nullptr);
    ADD_FAILURE() << "a journal of a newer format was resumed";
  } catch (const JournalError& e) {
    EXPECT_NE(std::string(e.what()).find("journal format " + newer + " (a newer scaratune's), this scaratune reads format " +
                                         std::to_string(JournalFormatVersion())),
              std::string::npos)
        << e.what();
  }
}


// The hand-written schemas and metrics reference name what the table names:
// a row added to kMetricTable fails here until schema/ and
// docs/reference/metrics.md describe it, with the table's unit.
json ReadSchema(const std::string& name) {
  std::ifstream in(std::string(SCARATUNE_SOURCE_DIR) + "/schema/" + name);
  EXPECT_TRUE(in) << name;
  return json::parse(in);
}

std::set<std::string> TableNames(bool per_joint) {
  std::set<std::string> names;
  for (const MetricField<double>& f : kMetricTable<double>) {
    if (f.per_joint() == per_joint) names.insert(f.name);
  }
  return names;
}

TEST(MetricTable, TheStudySchemaNamesEveryMetric) {
  const json schema = ReadSchema("study.schema.json");
  std::set<std::string> names;
  for (const json& n : schema.at("$defs").at("metric_name").at("enum")) names.insert(n.get<std::string>());
  std::set<std::string> all = TableNames(true);
  all.merge(TableNames(false));
  EXPECT_EQ(names, all);
}

TEST(MetricTable, TheOutputSchemasDescribeEveryMetricWithItsUnit) {
  for (const char* file : {"summary.schema.json", "result.schema.json", "pareto.schema.json"}) {
    const json schema = ReadSchema(file);
    const json& joint = schema.at("$defs").at("joint_metrics").at("properties");
    std::set<std::string> names;
    for (const auto& [name, property] : joint.items()) names.insert(name);
    EXPECT_EQ(names, TableNames(true)) << file;
    for (const MetricField<double>& f : kMetricTable<double>) {
      if (!f.per_joint() || !joint.contains(f.name)) continue;
      const std::string unit = joint.at(f.name).value("x-unit", std::string());
      EXPECT_TRUE(unit == f.unit || (std::string(f.unit).empty() && unit == "1"))  // "1": a fraction
          << file << ": " << f.name << " has x-unit '" << unit << "', the table '" << f.unit << "'";
    }
    // The run's own metrics sit beside "joints" in some object of the schema.
    std::set<std::string> run_names;
    std::function<void(const json&)> find = [&](const json& node) {
      if (node.is_object()) {
        if (node.contains("properties") && node["properties"].contains("joints") &&
            node["properties"]["joints"].contains("items") &&
            node["properties"]["joints"]["items"].value("$ref", std::string()) == "#/$defs/joint_metrics") {
          for (const auto& [name, property] : node["properties"].items()) {
            if (name != "joints") run_names.insert(name);
          }
        }
        for (const auto& [key, child] : node.items()) find(child);
      } else if (node.is_array()) {
        for (const json& child : node) find(child);
      }
    };
    find(schema);
    EXPECT_EQ(run_names, TableNames(false)) << file;
  }
}

TEST(MetricTable, TheMetricsReferenceHasARowPerMetric) {
  std::ifstream in(std::string(SCARATUNE_SOURCE_DIR) + "/docs/reference/metrics.md");
  ASSERT_TRUE(in);
  std::map<std::string, std::string> units;  // from rows "| `name` | unit | ..."
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    const std::size_t end = line.find('`', 3);
    const std::size_t bar = line.find('|', end);
    const std::size_t next = line.find('|', bar + 1);
    if (end == std::string::npos || bar == std::string::npos || next == std::string::npos) continue;
    std::string unit = line.substr(bar + 1, next - bar - 1);
    unit.erase(0, unit.find_first_not_of(' '));
    unit.erase(unit.find_last_not_of(' ') + 1);
    units[line.substr(3, end - 3)] = unit;
  }
  for (const MetricField<double>& f : kMetricTable<double>) {
    ASSERT_TRUE(units.count(f.name)) << "docs/reference/metrics.md has no row for " << f.name;
    const std::string unit = units[f.name];
    EXPECT_TRUE(unit == f.unit || (std::string(f.unit).empty() && (unit == "—" || unit == "-" || unit == "1")))
        << f.name << ": '" << unit << "' in the reference, '" << f.unit << "' in the table";
  }
}

}  // namespace metric_table_test
}  // namespace scaratune
