// The journal of tune and pareto studies (journal.h): exact round trip of
// cost results, replay on resume, the torn last line and the corrupt middle
// line, the header check, and concurrent appends.
#include "scaratune/evaluation/journal.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "test_util.h"

namespace scaratune {
namespace journal_test {

namespace fs = std::filesystem;
using nlohmann::json;

bool SameBits(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::memcmp(&a, &b, sizeof(double)) == 0;
}

bool SameBits(const std::optional<double>& a, const std::optional<double>& b) {
  return a.has_value() == b.has_value() && (!a || SameBits(*a, *b));
}

void ExpectSame(const CostResult& a, const CostResult& b) {
  EXPECT_TRUE(SameBits(a.cost, b.cost));
  ASSERT_EQ(a.objective_terms.size(), b.objective_terms.size());
  for (std::size_t i = 0; i < a.objective_terms.size(); ++i) {
    EXPECT_TRUE(SameBits(a.objective_terms[i], b.objective_terms[i])) << i << ": " << a.objective_terms[i];
  }
  ASSERT_EQ(a.constraint_values.size(), b.constraint_values.size());
  for (std::size_t i = 0; i < a.constraint_values.size(); ++i) {
    EXPECT_TRUE(SameBits(a.constraint_values[i], b.constraint_values[i])) << i << ": " << a.constraint_values[i];
  }
  EXPECT_EQ(a.feasible, b.feasible);
  EXPECT_EQ(a.failed, b.failed);
  EXPECT_EQ(a.failure, b.failure);
  EXPECT_EQ(a.failure_kind, b.failure_kind);
  ASSERT_EQ(a.metrics.size(), b.metrics.size());
  for (auto ia = a.metrics.begin(), ib = b.metrics.begin(); ia != a.metrics.end(); ++ia, ++ib) {
    EXPECT_EQ(ia->first, ib->first);
    EXPECT_TRUE(SameBits(ia->second.control_energy, ib->second.control_energy));
    EXPECT_EQ(ia->second.has_disturbance, ib->second.has_disturbance);
    EXPECT_TRUE(ia->second.computed == ib->second.computed);
    for (int j = 0; j < 2; ++j) {
      const JointMetrics &x = ia->second.joints[j], &y = ib->second.joints[j];
      EXPECT_TRUE(SameBits(x.rise_time, y.rise_time));
      EXPECT_TRUE(SameBits(x.settling_time, y.settling_time));
      EXPECT_TRUE(SameBits(x.overshoot, y.overshoot));
      EXPECT_TRUE(SameBits(x.steady_state_error, y.steady_state_error));
      EXPECT_TRUE(SameBits(x.max_abs_error, y.max_abs_error));
      EXPECT_TRUE(SameBits(x.iae, y.iae));
      EXPECT_TRUE(SameBits(x.ise, y.ise));
      EXPECT_TRUE(SameBits(x.itae, y.itae));
      EXPECT_TRUE(SameBits(x.peak_torque, y.peak_torque));
      EXPECT_TRUE(SameBits(x.saturation_fraction, y.saturation_fraction));
      EXPECT_TRUE(SameBits(x.torque_reversals, y.torque_reversals));
      EXPECT_TRUE(SameBits(x.peak_deviation, y.peak_deviation));
      EXPECT_TRUE(SameBits(x.recovery_time, y.recovery_time));
      EXPECT_TRUE(SameBits(x.iae_after, y.iae_after));
    }
  }
}

// Doubles from random bit patterns (every exponent, subnormals included) and the edge cases.
std::vector<double> HardDoubles(std::size_t count) {
  std::vector<double> out = {0.0,
                             -0.0,
                             0.1,
                             1.0 / 3.0,
                             std::numeric_limits<double>::denorm_min(),
                             std::numeric_limits<double>::min(),
                             std::numeric_limits<double>::max(),
                             -std::numeric_limits<double>::max(),
                             9007199254740993.0,
                             std::nextafter(1.0, 2.0),
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::quiet_NaN()};
  std::mt19937_64 rng(12345);
  while (out.size() < count) {
    const std::uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof(v));
    if (!std::isnan(v)) out.push_back(v);
  }
  return out;
}

CostResult SampleResult(const std::vector<double>& pool, std::size_t* next) {
  const auto take = [&]() { return pool[(*next)++ % pool.size()]; };
  CostResult r;
  r.cost = take();
  r.objective_terms = {take(), take(), take()};
  r.constraint_values = {take(), -std::numeric_limits<double>::infinity()};
  r.feasible = false;
  r.failed = true;
  r.failure = "run \"step\" x bs: diverged at t = 0.1 s: non-finite state\n(quoted)";
  r.failure_kind = "diverged";
  for (std::size_t s = 0; s < 2; ++s) {
    RunMetrics m;
    for (JointMetrics& jm : m.joints) {
      jm.rise_time = take();
      jm.settling_time = std::nullopt;
      jm.overshoot = take();
      jm.steady_state_error = take();
      jm.max_abs_error = take();
      jm.iae = take();
      jm.ise = take();
      jm.itae = take();
      jm.peak_torque = take();
      jm.saturation_fraction = take();
      jm.torque_reversals = take();
      jm.peak_deviation = s == 0 ? std::nullopt : std::optional<double>(take());
      jm.recovery_time = take();
      jm.iae_after = std::nullopt;
    }
    m.control_energy = take();
    m.has_disturbance = s == 1;
    if (s == 1) {  // a tuning candidate's runs carry only the metrics of its terms
      m.computed = MetricSet();
      for (const char* name : {"itae", "recovery_time", "control_energy"}) m.computed.Add(name);
    }
    r.metrics[{s, 1 - s}] = m;
  }
  return r;
}

TEST(JournalJson, CostResultsRoundTripBitForBit) {
  const std::vector<double> pool = HardDoubles(4000);
  std::size_t next = 0;
  while (next < pool.size()) {
    const CostResult r = SampleResult(pool, &next);
    const CostResult back = CostResultFromJournal(json::parse(JournalJson(r).dump()));
    ExpectSame(r, back);
    if (HasFailure()) break;
  }
}

// JournalText writes the document JournalJson builds, in the same key order:
// parsed back it is that document, and nlohmann's own dump of it is the text
// up to the numbers' spelling (shortest round trip either way).
TEST(JournalJson, TextIsTheDocument) {
  const std::vector<double> pool = HardDoubles(4000);
  std::size_t next = 0;
  while (next < pool.size()) {
    CostResult r = SampleResult(pool, &next);
    if (next % 2 == 0) {  // the fields of studies with terms over the uncertainty set
      r.uncertain_values = {pool[next % pool.size()], std::nullopt};
      r.failed_samples = 7;
    }
    const std::string text = JournalText(r);
    const json parsed = json::parse(text);
    const json document = JournalJson(r);
    ASSERT_EQ(parsed, document) << text;
    // Every key, nested ones too, in nlohmann's order (the same strings in both texts).
    const auto keys = [](const std::string& t) {
      std::vector<std::string> out;
      const std::regex key("\"([a-z_]+)\":");
      for (auto it = std::sregex_iterator(t.begin(), t.end(), key); it != std::sregex_iterator(); ++it) {
        out.push_back((*it)[1]);
      }
      return out;
    };
    EXPECT_EQ(keys(text), keys(document.dump()));
    ExpectSame(r, CostResultFromJournal(parsed));
    if (HasFailure()) break;
  }
  const CostResult empty;
  EXPECT_EQ(json::parse(JournalText(empty)), JournalJson(empty));
  EXPECT_EQ(JournalText(empty), JournalJson(empty).dump());  // no number but 0 to spell differently
}

TEST(JournalJson, MalformedResultIsAJournalError) {
  json j = JournalJson(CostResult());
  j["cost"] = "1.5";
  EXPECT_THROW(CostResultFromJournal(j), JournalError);
  j = JournalJson(CostResult());
  j.erase("metrics");
  EXPECT_THROW(CostResultFromJournal(j), JournalError);
}

class JournalFile : public scaratune_test::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    path_ = dir_ + "/journal.jsonl";
  }

  std::string Text() const { return scaratune_test::ReadText(path_); }
  std::vector<std::string> Lines() const { return scaratune_test::Lines(Text()); }
  void WriteText(const std::string& text) const { scaratune_test::WriteText(path_, text); }

  // A fresh journal with `n` entries "k/<i>" of values {i, i/3} and cost i/7.
  void WriteEntries(int n) {
    Journal journal(path_, "tune", "abc", /*resume=*/false, nullptr);
    for (int i = 0; i < n; ++i) journal.Append("k/" + std::to_string(i), Values(i), Result(i));
  }
  static std::vector<double> Values(int i) { return {static_cast<double>(i), i / 3.0}; }
  static CostResult Result(int i) {
    CostResult r;
    r.cost = i / 7.0;
    r.objective_terms = {i / 7.0};
    return r;
  }

  std::string path_;
};

TEST_F(JournalFile, ResumeReplaysEntriesWithTheSameValuesOnly) {
  WriteEntries(3);
  ASSERT_EQ(Lines().size(), 4u);  // header + 3
  std::string warnings;
  Journal journal(path_, "tune", "abc", /*resume=*/true, &warnings);
  EXPECT_EQ(warnings, "");
  EXPECT_EQ(journal.entries_read(), 3);
  for (int i = 0; i < 3; ++i) {
    const std::optional<CostResult> r = journal.Lookup("k/" + std::to_string(i), Values(i));
    ASSERT_TRUE(r) << i;
    ExpectSame(*r, Result(i));
  }
  std::vector<double> other = Values(1);
  other[1] = std::nextafter(other[1], 1.0);
  EXPECT_FALSE(journal.Lookup("k/1", other));
  EXPECT_FALSE(journal.Lookup("k/9", Values(9)));
  EXPECT_EQ(journal.replayed(), 3);
  EXPECT_EQ(journal.mismatches(), 1);
  journal.Append("k/3", Values(3), Result(3));
  journal.Append("k/1", other, Result(1));  // key already in the journal: not written twice
  journal.Sync();
  EXPECT_EQ(journal.appended(), 1);
  EXPECT_EQ(journal.error(), "");
  EXPECT_EQ(Lines().size(), 5u);
}

TEST_F(JournalFile, FreshOpenReplacesAnOldJournal) {
  WriteEntries(3);
  { Journal journal(path_, "tune", "abc", /*resume=*/false, nullptr); }
  EXPECT_EQ(Lines().size(), 1u);
}

TEST_F(JournalFile, TornLastLineIsDroppedWithAWarningAndCut) {
  WriteEntries(3);
  const std::string text = Text();
  const std::size_t last_start = text.rfind('\n', text.size() - 2) + 1;
  const std::string torn = text.substr(0, last_start + (text.size() - last_start) / 2);
  WriteText(torn);
  std::string warnings;
  {
    Journal journal(path_, "tune", "abc", /*resume=*/true, &warnings);
    EXPECT_NE(warnings.find("line 4"), std::string::npos) << warnings;
    EXPECT_EQ(journal.entries_read(), 2);
    EXPECT_EQ(Text(), text.substr(0, last_start));
    EXPECT_FALSE(journal.Lookup("k/2", Values(2)));
    journal.Append("k/2", Values(2), Result(2));
  }
  EXPECT_EQ(Text(), text);  // the same bytes as before the tear
}

TEST_F(JournalFile, CompleteLastLineWithoutNewlineIsKept) {
  WriteEntries(2);
  std::string text = Text();
  text.pop_back();
  WriteText(text);
  {
    std::string warnings;
    Journal journal(path_, "tune", "abc", /*resume=*/true, &warnings);
    EXPECT_EQ(warnings, "");
    EXPECT_EQ(journal.entries_read(), 2);
    journal.Append("k/2", Values(2), Result(2));
  }
  const std::vector<std::string> lines = Lines();
  ASSERT_EQ(lines.size(), 4u);
  for (const std::string& line : lines) EXPECT_TRUE(json::accept(line)) << line;
}

TEST_F(JournalFile, EmptyOrTornHeaderStartsAfresh) {
  for (const std::string& text : {std::string(), std::string("{\"scaratune_jou")}) {
    WriteText(text);
    std::string warnings;
    {
      Journal journal(path_, "tune", "abc", /*resume=*/true, &warnings);
      EXPECT_NE(warnings, "");
      EXPECT_EQ(journal.entries_read(), 0);
      journal.Append("k/0", Values(0), Result(0));
    }
    const std::vector<std::string> lines = Lines();
    ASSERT_EQ(lines.size(), 2u);
    EXPECT_EQ(json::parse(lines[0]).at("study"), "abc");
    EXPECT_NO_THROW(Journal(path_, "tune", "abc", /*resume=*/true, nullptr));
  }
}

TEST_F(JournalFile, CorruptMiddleLineIsAnErrorNamingTheLine) {
  WriteEntries(4);
  std::vector<std::string> lines = Lines();
  lines[2] = lines[2].substr(0, lines[2].size() / 2);  // line 3 of 5
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  WriteText(text);
  try {
    Journal journal(path_, "tune", "abc", /*resume=*/true, nullptr);
    FAIL() << "no error";
  } catch (const JournalError& e) {
    EXPECT_NE(std::string(e.what()).find(path_ + " line 3"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Text(), text);  // left as it was
}

TEST_F(JournalFile, EntryWithoutValuesIsAnErrorNamingTheLine) {
  WriteEntries(2);
  std::vector<std::string> lines = Lines();
  json j = json::parse(lines[1]);
  j.erase("values");
  lines[1] = j.dump();
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  WriteText(text);
  try {
    Journal journal(path_, "tune", "abc", /*resume=*/true, nullptr);
    FAIL() << "no error";
  } catch (const JournalError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
}

TEST_F(JournalFile, HeaderOfAnotherStudyOrCommandIsRejected) {
  WriteEntries(1);
  EXPECT_THROW(Journal(path_, "tune", "other", /*resume=*/true, nullptr), JournalError);
  EXPECT_THROW(Journal(path_, "pareto", "abc", /*resume=*/true, nullptr), JournalError);
}

TEST_F(JournalFile, ResumeWithoutAJournalIsAnError) {
  EXPECT_THROW(Journal(path_, "tune", "abc", /*resume=*/true, nullptr), JournalError);
  EXPECT_FALSE(fs::exists(path_));
}

TEST_F(JournalFile, ConcurrentAppendsGiveWholeLines) {
  {
    Journal journal(path_, "tune", "abc", /*resume=*/false, nullptr);
    const auto append = [&](int thread) {
      for (int i = 0; i < 300; ++i) journal.Append(std::to_string(thread) + "/" + std::to_string(i), Values(i), Result(i));
    };
    std::thread a(append, 0), b(append, 1);
    a.join();
    b.join();
    EXPECT_EQ(journal.appended(), 600);
  }
  const std::vector<std::string> lines = Lines();
  ASSERT_EQ(lines.size(), 601u);
  std::set<std::string> keys;
  for (std::size_t i = 1; i < lines.size(); ++i) keys.insert(json::parse(lines[i]).at("key").get<std::string>());
  EXPECT_EQ(keys.size(), 600u);
}

TEST(StudyFingerprint, DiffersWithTheSpecAndTheCommand) {
  Study a = ParseStudy(json{{"name", "a"}, {"scenarios", json::array({{{"name", "s"}, {"reference", {{"type", "step"}, {"target", {0, 1}}}}}})},
                            {"controllers", json::array({{{"name", "bs"}, {"type", "backstepping"}}})}},
                       "a.json");
  Study b = a;
  b.simulation.duration *= 2;  // a resolved field
  Study c = a;
  c.source["tuning"] = {{"optimizer", {{"seed", 2}}}};  // the resolved document has no tuning block
  EXPECT_EQ(StudyFingerprint("tune", a), StudyFingerprint("tune", a));
  EXPECT_NE(StudyFingerprint("tune", a), StudyFingerprint("pareto", a));
  EXPECT_NE(StudyFingerprint("tune", a), StudyFingerprint("tune", b));
  EXPECT_NE(StudyFingerprint("tune", a), StudyFingerprint("tune", c));
}

}  // namespace journal_test
}  // namespace scaratune
