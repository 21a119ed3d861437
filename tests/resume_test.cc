// Long studies as separate processes (src/cli/main.cc): a tune or pareto
// study killed with SIGKILL at several points and resumed with --resume ends
// with the same result files, byte for byte (timing fields aside), and the
// same journal entries, as an uninterrupted run; SIGINT stops it with partial
// results and a resume hint; results do not depend on the thread count or on
// the run.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "test_util.h"

extern char** environ;

namespace resume_test {

namespace fs = std::filesystem;
using nlohmann::json;

using scaratune_test::Lines;
using scaratune_test::ReadText;
using scaratune_test::Snapshot;

long LineCount(const std::string& path) {
  const std::string text = ReadText(path);
  long n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

// The file's text with the value of every "wall_time_s" member replaced by
// "T", textually: every other byte (formatting, key order, number digits) must
// match the uninterrupted run's.
std::string WithoutTiming(const std::string& text) {
  static const std::regex timing("(\"wall_time_s\": )[-+0-9.eE]+");
  return std::regex_replace(text, timing, "$1T");
}

std::set<std::string> JournalKeys(const std::string& path) {
  std::set<std::string> keys;
  const std::vector<std::string> lines = Lines(ReadText(path));
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::string key = json::parse(lines[i]).at("key").get<std::string>();
    EXPECT_TRUE(keys.insert(key).second) << "key twice: " << key;
  }
  return keys;
}

// A study of a few hundred cheap evaluations (backstepping on the exact
// model, two scenarios, a constraint) with parallel restarts and a local polish.
json BaseStudy(const std::string& name, int threads) {
  return {{"name", name},
          {"simulation", {{"duration", 0.5}, {"output_step", 0.01}, {"rtol", 1e-8}, {"atol", 1e-11}}},
          {"scenarios", json::array({{{"name", "step2"}, {"reference", {{"type", "step"}, {"target", {0, 1}}}}},
                                     {{"name", "step12"}, {"reference", {{"type", "step"}, {"target", {0.5, -0.5}}}}}})},
          {"controllers",
           json::array({{{"name", "bs"}, {"type", "backstepping"}, {"k1", {20, 20}}, {"k2", {2000, 2000}}}})},
          {"tuning",
           {{"parameters", json::array({{{"path", "/controllers/0/k1/0"}, {"lower", 5}, {"upper", 100}, {"scale", "log"}},
                                        {{"path", "/controllers/0/k1/1"}, {"lower", 5}, {"upper", 100}, {"scale", "log"}},
                                        {{"path", "/controllers/0/k2/0"}, {"lower", 200}, {"upper", 5000}, {"scale", "log"}}})},
            {"constraints", json::array({{{"metric", "overshoot"}, {"joint", "max"}, {"max", 5}, {"scenario", "step12"}}})},
            {"threads", threads}}}};
}

json ObjectiveTerms() {
  return json::array({{{"metric", "ise"}, {"joint", "sum"}, {"scenario", {"step2", "step12"}}},
                      {{"metric", "peak_torque"}, {"joint", "max"}, {"weight", 2e-5}, {"scenario", {"step2", "step12"}}}});
}

json TuneStudy(int threads) {
  json d = BaseStudy("resume_tune", threads);
  d["tuning"]["objective"] = ObjectiveTerms();
  d["tuning"]["optimizer"] = {{"algorithm", "LN_COBYLA"}, {"max_evaluations", 300}, {"restarts", 3}, {"seed", 7},
                              {"local", {{"algorithm", "LN_BOBYQA"}, {"max_evaluations", 60}}}};
  return d;
}

json ParetoStudy() {
  json d = BaseStudy("resume_pareto", 2);
  d["tuning"]["optimizer"] = {{"algorithm", "LN_COBYLA"}, {"max_evaluations", 40}, {"seed", 3}};
  d["pareto"] = {{"objectives", ObjectiveTerms()}, {"points", 3}};
  d["pareto"]["objectives"][1].erase("weight");
  return d;
}

// The same study searched by pagmo: pso_gen (one batch per generation) or
// sade (one candidate at a time), under the overshoot constraint.
json PagmoTuneStudy(int threads, const std::string& algorithm) {
  json d = BaseStudy("resume_pagmo", threads);
  d["tuning"]["objective"] = ObjectiveTerms();
  d["tuning"]["optimizer"] = {{"library", "pagmo"}, {"algorithm", algorithm}, {"population", 16},
                              {"generations", 12}, {"seed", 4}};
  return d;
}

json PagmoParetoStudy() {
  json d = ParetoStudy();
  d["name"] = "resume_pagmo_pareto";
  d["tuning"]["optimizer"] = {{"library", "pagmo"}, {"population", 12}, {"generations", 10}, {"seed", 5}};
  d["pareto"]["method"] = "nsga2";
  return d;
}

// Robust tuning: the objective over 8 sampled inertias and loads (each
// candidate = 16 runs in one batch), a failure-rate chance constraint, and the
// nominal overshoot constraint.
json RobustTuneStudy(int threads) {
  json d = BaseStudy("resume_robust", threads);
  d["scenarios"][0]["disturbances"] = json::array({{{"joint", 1}, {"start", 0.3}, {"torque", 0.1}}});
  d["uncertainty"] = {{"samples", 8}, {"seed", 2},
                      {"parameters", json::array({{{"path", "/plant/inertia_scale"}, {"distribution", "uniform"},
                                                   {"min", 0.8}, {"max", 1.2}},
                                                  {{"path", "/scenarios/0/disturbances/0/torque"},
                                                   {"distribution", "uniform"}, {"min", 0.05}, {"max", 0.15}}})}};
  d["tuning"]["objective"] = json::array(
      {{{"metric", "ise"}, {"joint", "sum"}, {"scenario", {"step2", "step12"}}, {"over", "uncertainty"},
        {"statistic", "quantile"}, {"q", 0.9}},
       {{"metric", "peak_torque"}, {"joint", "max"}, {"weight", 2e-5}, {"scenario", "step12"}}});
  d["tuning"]["constraints"].push_back(
      {{"scenario", {"step2", "step12"}}, {"over", "uncertainty"}, {"statistic", "failure_rate"}, {"max", 0.1}});
  d["tuning"]["optimizer"] = {{"algorithm", "LN_COBYLA"}, {"max_evaluations", 60}, {"seed", 7}};
  return d;
}

// Ceres (Levenberg-Marquardt on the tracking residuals of the two steps):
// each iteration's point is a journaled evaluation.
json CeresTuneStudy() {
  json d = BaseStudy("resume_ceres", 2);
  d["tuning"].erase("constraints");
  d["tuning"]["objective"] = json::array({{{"metric", "ise"}, {"joint", "sum"}, {"scenario", {"step2", "step12"}}}});
  d["tuning"]["optimizer"] = {{"library", "ceres"}, {"max_iterations", 12}};
  return d;
}

// SLSQP on the cost's exact gradient (gradient.h) under the overshoot
// constraint: the journal's lines of gradient evaluations hold the gradient.
json GradientTuneStudy(int threads = 2) {
  json d = BaseStudy("resume_gradient", threads);
  d["tuning"]["objective"] = json::array({{{"metric", "ise"}, {"joint", "sum"}, {"scenario", {"step2", "step12"}}},
                                          {{"metric", "control_energy"}, {"weight", 1e-6}, {"scenario", "step2"}}});
  d["tuning"]["optimizer"] = {{"algorithm", "LD_SLSQP"}, {"max_evaluations", 40}};
  return d;
}

// The journal's lines after its header (the header names the spec, which differs in `threads`).
std::vector<std::string> JournalEntries(const std::string& path) {
  std::vector<std::string> lines = Lines(ReadText(path));
  if (!lines.empty()) lines.erase(lines.begin());
  return lines;
}

class Resume : public scaratune_test::TempDirTest {
 protected:
  std::string Write(const std::string& name, const json& doc) { return TempDirTest::Write(name, doc.dump(2)); }

  struct Process {
    pid_t pid = -1;
    std::string err_path;
  };

  Process Start(const std::vector<std::string>& args) {
    static int count = 0;
    Process p;
    p.err_path = dir_ + "/stderr." + std::to_string(count++);
    std::vector<std::string> argv_strings{SCARATUNE_CLI};
    argv_strings.insert(argv_strings.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& s : argv_strings) argv.push_back(s.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, p.err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    EXPECT_EQ(posix_spawn(&p.pid, argv[0], &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    return p;
  }

  static int Wait(const Process& p, bool* signalled = nullptr) {
    int status = 0;
    ::waitpid(p.pid, &status, 0);
    if (signalled) *signalled = WIFSIGNALED(status);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }

  // Runs to the end; returns the exit status and the standard error.
  int RunToEnd(const std::vector<std::string>& args, std::string* err = nullptr) {
    const Process p = Start(args);
    const int code = Wait(p);
    if (err) *err = ReadText(p.err_path);
    return code;
  }

  // Sends `sig` once `journal` holds at least `lines` lines. Fails the test
  // if the study ended before.
  int SignalAt(const std::vector<std::string>& args, const std::string& journal, long lines, int sig,
               std::string* err = nullptr) {
    const Process p = Start(args);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    bool ended = false;
    while (LineCount(journal) < lines) {
      int status = 0;
      if (::waitpid(p.pid, &status, WNOHANG) == p.pid) {
        ended = true;
        break;
      }
      if (std::chrono::steady_clock::now() > deadline) break;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    EXPECT_FALSE(ended) << "the study ended before its journal had " << lines << " lines";
    if (ended) return 0;
    ::kill(p.pid, sig);
    const int code = Wait(p);
    if (err) *err = ReadText(p.err_path);
    return code;
  }

  void ExpectSameFiles(const std::string& a, const std::string& b, const std::vector<std::string>& json_files,
                       const std::vector<std::string>& text_files) {
    for (const std::string& f : json_files) {
      const std::string text_a = ReadText(a + "/" + f), text_b = ReadText(b + "/" + f);
      ASSERT_FALSE(text_a.empty()) << f;
      EXPECT_EQ(WithoutTiming(text_a), WithoutTiming(text_b)) << f;
    }
    for (const std::string& f : text_files) EXPECT_EQ(ReadText(a + "/" + f), ReadText(b + "/" + f)) << f;
  }

  // pareto.json, front.csv and every front/<i>.json (the specs of the front).
  void ExpectSameParetoFiles(const std::string& a, const std::string& b) {
    std::vector<std::string> json_files{"pareto.json"};
    const std::size_t n = json::parse(ReadText(a + "/pareto.json")).at("front").size();
    EXPECT_GT(n, 1u);
    for (std::size_t i = 0; i < n; ++i) json_files.push_back("front/" + std::to_string(i) + ".json");
    EXPECT_FALSE(std::filesystem::exists(b + "/front/" + std::to_string(n) + ".json"));
    ExpectSameFiles(a, b, json_files, {"front.csv"});
  }

};

TEST_F(Resume, TuneKilledAtSeveralPointsResumesToTheUninterruptedResults) {
  const std::string spec = Write("tune.json", TuneStudy(2));
  const std::string ref = dir_ + "/reference";
  ASSERT_EQ(RunToEnd({"tune", spec, "--out", ref}), 0);
  const long total = LineCount(ref + "/journal.jsonl");
  ASSERT_GT(total, 300);
  const std::set<std::string> keys = JournalKeys(ref + "/journal.jsonl");
  const std::vector<std::string> json_files{"result.json", "best_spec.json"}, text_files{"history.csv", "best_gains.csv"};

  struct Case {
    std::string name;
    std::vector<double> kill_fractions;  // one kill per entry (of the journal's final length); then resume to the end
    bool tear_last_line = false;
  };
  const std::vector<Case> cases{{"at start", {0.0}},
                                {"a third in", {0.33}},
                                {"during the local polish", {0.9}},
                                {"twice", {0.25, 0.6}},
                                {"with a torn last line", {0.5}, true}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string out = dir_ + "/" + std::to_string(&c - cases.data());
    const std::string journal = out + "/journal.jsonl";
    for (std::size_t k = 0; k < c.kill_fractions.size(); ++k) {
      std::vector<std::string> args{"tune", spec, "--out", out};
      if (k > 0) args.push_back("--resume");
      const long at = std::max<long>(1, static_cast<long>(c.kill_fractions[k] * total));
      EXPECT_EQ(SignalAt(args, journal, at, SIGKILL), -SIGKILL);
      EXPECT_LT(LineCount(journal), total);
    }
    if (c.tear_last_line) {
      std::string text = ReadText(journal);
      const std::size_t last = text.rfind('\n', text.size() - 2) + 1;
      text.resize(last + (text.size() - last) / 2);
      std::ofstream(journal, std::ios::binary | std::ios::trunc) << text;
    }
    const long stored = LineCount(journal) - 1;  // complete entries after the header
    std::string err;
    ASSERT_EQ(RunToEnd({"tune", spec, "--out", out, "--resume"}, &err), 0) << err;
    // Every stored evaluation replayed, every other one evaluated once.
    long replayed = -1, fresh = -1, sum = -1, results = -1;
    const std::size_t at = err.find("journal: ");
    ASSERT_NE(at, std::string::npos) << err;
    ASSERT_EQ(std::sscanf(err.c_str() + at,
                          "journal: %ld replayed + %ld new = %ld evaluations (the spec's point and the %ld of the results)",
                          &replayed, &fresh, &sum, &results),
              4)
        << err;
    EXPECT_EQ(replayed, stored);
    EXPECT_EQ(fresh, total - 1 - stored);
    EXPECT_EQ(sum, replayed + fresh);
    EXPECT_EQ(results + 1, sum);  // result.json's evaluations and the baseline
    EXPECT_EQ(json::parse(ReadText(out + "/result.json"))["evaluations"].get<long>(), results);
    if (c.tear_last_line) EXPECT_NE(err.find("incomplete"), std::string::npos) << err;
    ExpectSameFiles(ref, out, json_files, text_files);
    EXPECT_EQ(LineCount(journal), total);
    EXPECT_EQ(JournalKeys(journal), keys);
  }
}

TEST_F(Resume, SigintWritesPartialResultsAndSaysHowToResume) {
  const std::string spec = Write("tune.json", TuneStudy(2));
  const std::string ref = dir_ + "/reference", out = dir_ + "/out";
  ASSERT_EQ(RunToEnd({"tune", spec, "--out", ref}), 0);
  const long total = LineCount(ref + "/journal.jsonl");
  std::string err;
  EXPECT_EQ(SignalAt({"tune", spec, "--out", out}, out + "/journal.jsonl", total / 2, SIGINT, &err), 130);
  EXPECT_NE(err.find("interrupted after"), std::string::npos) << err;
  EXPECT_NE(err.find("resume with: scaratune tune " + spec + " --out " + out + " --resume"), std::string::npos) << err;
  const json partial = json::parse(ReadText(out + "/result.json"));
  EXPECT_EQ(partial["status"], "interrupted");
  EXPECT_LT(partial["evaluations"].get<long>(), total - 1);
  EXPECT_EQ(partial["evaluations"].get<long>(), LineCount(out + "/journal.jsonl") - 2);  // header, baseline

  ASSERT_EQ(RunToEnd({"tune", spec, "--out", out, "--resume"}, &err), 0) << err;
  ExpectSameFiles(ref, out, {"result.json", "best_spec.json"}, {"history.csv"});
}

TEST_F(Resume, ParetoKilledAndResumedGivesTheUninterruptedFront) {
  const std::string spec = Write("pareto.json", ParetoStudy());
  const std::string ref = dir_ + "/reference", out = dir_ + "/out";
  ASSERT_EQ(RunToEnd({"pareto", spec, "--out", ref}), 0);
  const long total = LineCount(ref + "/journal.jsonl");
  ASSERT_GT(total, 100);
  EXPECT_EQ(SignalAt({"pareto", spec, "--out", out}, out + "/journal.jsonl", total / 2, SIGKILL), -SIGKILL);
  std::string err;
  ASSERT_EQ(RunToEnd({"pareto", spec, "--out", out, "--resume"}, &err), 0) << err;
  ExpectSameParetoFiles(ref, out);
  EXPECT_EQ(JournalKeys(out + "/journal.jsonl"), JournalKeys(ref + "/journal.jsonl"));
}

TEST_F(Resume, ParetoStopsOnSigtermWithPartialResultsAndResumes) {
  const std::string spec = Write("pareto.json", ParetoStudy());
  const std::string ref = dir_ + "/reference", out = dir_ + "/out";
  ASSERT_EQ(RunToEnd({"pareto", spec, "--out", ref}), 0);
  const long total = LineCount(ref + "/journal.jsonl");
  std::string err;
  EXPECT_EQ(SignalAt({"pareto", spec, "--out", out}, out + "/journal.jsonl", total / 3, SIGTERM, &err), 143);
  EXPECT_NE(err.find("resume with: scaratune pareto " + spec + " --out " + out + " --resume"), std::string::npos) << err;
  const json partial = json::parse(ReadText(out + "/pareto.json"));
  EXPECT_EQ(partial["status"], "interrupted");
  ASSERT_EQ(RunToEnd({"pareto", spec, "--out", out, "--resume"}, &err), 0) << err;
  ExpectSameParetoFiles(ref, out);
}

TEST_F(Resume, ResumeOfAnotherStudyIsRefusedAndChangesNothing) {
  const std::string spec = Write("tune.json", TuneStudy(2));
  const std::string out = dir_ + "/out";
  ASSERT_EQ(RunToEnd({"tune", spec, "--out", out}), 0);
  const std::string before = ReadText(out + "/journal.jsonl"), result = ReadText(out + "/result.json");
  json other = TuneStudy(2);
  other["tuning"]["optimizer"]["seed"] = 8;
  const std::string other_spec = Write("other.json", other);
  std::string err;
  EXPECT_EQ(RunToEnd({"tune", other_spec, "--out", out, "--resume"}, &err), 2);
  EXPECT_NE(err.find(out + "/journal.jsonl"), std::string::npos) << err;
  EXPECT_EQ(ReadText(out + "/journal.jsonl"), before);
  EXPECT_EQ(ReadText(out + "/result.json"), result);
  EXPECT_EQ(RunToEnd({"tune", spec, "--out", dir_ + "/empty", "--resume"}, &err), 2);
  EXPECT_NE(err.find("no journal to resume"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir_ + "/empty"));
}

TEST_F(Resume, CorruptJournalLineIsRefusedAndChangesNothing) {
  const std::string spec = Write("tune.json", TuneStudy(2));
  const std::string out = dir_ + "/out", journal = out + "/journal.jsonl";
  EXPECT_EQ(SignalAt({"tune", spec, "--out", out}, journal, 20, SIGKILL), -SIGKILL);
  std::vector<std::string> lines = Lines(ReadText(journal));
  ASSERT_GE(lines.size(), 5u);
  lines[3] = "{\"key\": \"tune/restart 0/2\", \"values\": [1, 2";
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  std::ofstream(journal, std::ios::binary | std::ios::trunc) << text;
  // The killed run's note in the lock file names a dead holder; whichever run
  // takes the lock next clears it, so the note is not a result to compare.
  auto before = Snapshot(out);
  EXPECT_NE(before[".scaratune.lock"], "");
  before[".scaratune.lock"] = "";
  std::string err;
  EXPECT_EQ(RunToEnd({"tune", spec, "--out", out, "--resume"}, &err), 2);
  EXPECT_NE(err.find(journal + " line 4: not valid JSON"), std::string::npos) << err;
  EXPECT_EQ(Snapshot(out), before);
}

TEST_F(Resume, ResultsAreTheSameOnOneAndTwoThreadsRunTwiceEach) {
  std::vector<std::string> outs;
  for (int threads : {1, 2}) {
    const std::string spec = Write("tune" + std::to_string(threads) + ".json", TuneStudy(threads));
    for (int run = 0; run < 2; ++run) {
      outs.push_back(dir_ + "/t" + std::to_string(threads) + "_" + std::to_string(run));
      ASSERT_EQ(RunToEnd({"tune", spec, "--out", outs.back()}), 0);
    }
  }
  // Same threads: every file equal; across thread counts the spec (threads) differs, the numbers must not.
  ExpectSameFiles(outs[0], outs[1], {"result.json", "best_spec.json"}, {"history.csv", "journal.jsonl"});
  // Parallel restarts interleave their journal lines: the same lines, in some order.
  ExpectSameFiles(outs[2], outs[3], {"result.json", "best_spec.json"}, {"history.csv"});
  std::vector<std::string> a = Lines(ReadText(outs[2] + "/journal.jsonl")), b = Lines(ReadText(outs[3] + "/journal.jsonl"));
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_EQ(a, b);
  EXPECT_EQ(ReadText(outs[0] + "/history.csv"), ReadText(outs[2] + "/history.csv"));
  const json one = json::parse(ReadText(outs[0] + "/result.json")), two = json::parse(ReadText(outs[2] + "/result.json"));
  for (const char* key : {"baseline", "best", "history", "evaluations", "termination", "details"}) {
    EXPECT_EQ(one[key], two[key]) << key;
  }
  EXPECT_EQ(one["optimizer"]["threads_used"], 1);
  EXPECT_EQ(two["optimizer"]["threads_used"], 2);
}

TEST_F(Resume, PagmoResultsAreIdenticalOnOneAndTwoThreads) {
  for (const std::string algorithm : {"pso_gen", "sade"}) {
    SCOPED_TRACE(algorithm);
    std::vector<std::string> outs;
    for (int threads : {1, 2}) {
      const std::string spec = Write(algorithm + std::to_string(threads) + ".json", PagmoTuneStudy(threads, algorithm));
      outs.push_back(dir_ + "/" + algorithm + std::to_string(threads));
      ASSERT_EQ(RunToEnd({"tune", spec, "--out", outs.back()}), 0);
    }
    EXPECT_EQ(ReadText(outs[0] + "/history.csv"), ReadText(outs[1] + "/history.csv"));
    // Batches are journaled in candidate order: the same lines in the same order.
    EXPECT_EQ(JournalEntries(outs[0] + "/journal.jsonl"), JournalEntries(outs[1] + "/journal.jsonl"));
    const json one = json::parse(ReadText(outs[0] + "/result.json")), two = json::parse(ReadText(outs[1] + "/result.json"));
    for (const char* key : {"baseline", "best", "history", "evaluations", "termination", "details", "failed_evaluations"}) {
      EXPECT_EQ(one[key], two[key]) << key;
    }
    EXPECT_EQ(one["evaluations"], 16 * 13);
    EXPECT_EQ(two["optimizer"]["threads_used"], 2);
  }
}

TEST_F(Resume, PagmoKilledMidGenerationResumesToTheUninterruptedResults) {
  for (const std::string algorithm : {"pso_gen", "sade"}) {
    SCOPED_TRACE(algorithm);
    const std::string spec = Write(algorithm + ".json", PagmoTuneStudy(2, algorithm));
    const std::string ref = dir_ + "/ref_" + algorithm, out = dir_ + "/out_" + algorithm;
    ASSERT_EQ(RunToEnd({"tune", spec, "--out", ref}), 0);
    const long total = LineCount(ref + "/journal.jsonl");
    // Header, baseline, then 13 generations of 16: a kill once 3.5 generations
    // are on disk lands inside generation 4 (pso_gen appends a generation at
    // its end, sade one candidate at a time).
    EXPECT_EQ(SignalAt({"tune", spec, "--out", out}, out + "/journal.jsonl", 2 + 16 * 3 + 8, SIGKILL), -SIGKILL);
    std::string err;
    EXPECT_EQ(SignalAt({"tune", spec, "--out", out, "--resume"}, out + "/journal.jsonl", total - 40, SIGINT, &err), 130);
    EXPECT_EQ(json::parse(ReadText(out + "/result.json"))["status"], "interrupted");
    ASSERT_EQ(RunToEnd({"tune", spec, "--out", out, "--resume"}, &err), 0) << err;
    ExpectSameFiles(ref, out, {"result.json", "best_spec.json"}, {"history.csv", "journal.jsonl"});
  }
}

TEST_F(Resume, PagmoParetoKilledAndResumedGivesTheUninterruptedFront) {
  const std::string spec = Write("pareto.json", PagmoParetoStudy());
  const std::string ref = dir_ + "/reference", out = dir_ + "/out";
  ASSERT_EQ(RunToEnd({"pareto", spec, "--out", ref}), 0);
  const long total = LineCount(ref + "/journal.jsonl");
  EXPECT_EQ(total, 2 + 12 * 11);
  EXPECT_EQ(SignalAt({"pareto", spec, "--out", out}, out + "/journal.jsonl", total / 2, SIGKILL), -SIGKILL);
  std::string err;
  ASSERT_EQ(RunToEnd({"pareto", spec, "--out", out, "--resume"}, &err), 0) << err;
  ExpectSameFiles(ref, out, {"pareto.json"}, {"front.csv", "journal.jsonl"});
}

TEST_F(Resume, RobustTuneKilledResumesToTheUninterruptedResultsOnOneAndTwoThreads) {
  const std::string ref = dir_ + "/reference", out = dir_ + "/out", one = dir_ + "/one";
  const std::string spec = Write("robust.json", RobustTuneStudy(2));
  ASSERT_EQ(RunToEnd({"tune", spec, "--out", ref}), 0);
  const long total = LineCount(ref + "/journal.jsonl");
  EXPECT_EQ(total, 2 + 60);
  const json result = json::parse(ReadText(ref + "/result.json"));
  ASSERT_EQ(result["best"]["uncertain_values"].size(), 4u);  // two objective terms, two constraints
  EXPECT_TRUE(result["best"]["uncertain_values"][1].is_null());
  EXPECT_EQ(SignalAt({"tune", spec, "--out", out}, out + "/journal.jsonl", total / 2, SIGKILL), -SIGKILL);
  std::string err;
  ASSERT_EQ(RunToEnd({"tune", spec, "--out", out, "--resume"}, &err), 0) << err;
  ExpectSameFiles(ref, out, {"result.json", "best_spec.json"}, {"history.csv", "journal.jsonl"});
  const std::string spec1 = Write("robust1.json", RobustTuneStudy(1));
  ASSERT_EQ(RunToEnd({"tune", spec1, "--out", one}), 0);
  EXPECT_EQ(ReadText(ref + "/history.csv"), ReadText(one + "/history.csv"));
  EXPECT_EQ(JournalEntries(ref + "/journal.jsonl"), JournalEntries(one + "/journal.jsonl"));
  // simulate best_spec.json gives the best cost again, its samples included.
  ASSERT_EQ(RunToEnd({"simulate", ref + "/best_spec.json", "--out", dir_ + "/sim"}), 0);
  const json summary = json::parse(ReadText(dir_ + "/sim/summary.json"));
  EXPECT_EQ(summary["tuning_cost"]["cost"], result["best"]["cost"]);
  EXPECT_EQ(summary["tuning_cost"]["uncertain_values"], result["best"]["uncertain_values"]);
}

TEST_F(Resume, CeresKilledOrInterruptedResumesToTheUninterruptedResults) {
  const std::string spec = Write("ceres.json", CeresTuneStudy());
  const std::string ref = dir_ + "/reference", killed = dir_ + "/killed", stopped = dir_ + "/stopped";
  ASSERT_EQ(RunToEnd({"tune", spec, "--out", ref}), 0);
  const long total = LineCount(ref + "/journal.jsonl");
  ASSERT_GT(total, 6);  // header, baseline, iterations
  const std::vector<std::string> json_files{"result.json", "best_spec.json"}, text_files{"history.csv", "journal.jsonl"};
  EXPECT_EQ(SignalAt({"tune", spec, "--out", killed}, killed + "/journal.jsonl", total / 2, SIGKILL), -SIGKILL);
  std::string err;
  ASSERT_EQ(RunToEnd({"tune", spec, "--out", killed, "--resume"}, &err), 0) << err;
  ExpectSameFiles(ref, killed, json_files, text_files);
  EXPECT_EQ(SignalAt({"tune", spec, "--out", stopped}, stopped + "/journal.jsonl", total / 2, SIGINT, &err), 130);
  const json partial = json::parse(ReadText(stopped + "/result.json"));
  EXPECT_EQ(partial["status"], "interrupted");
  EXPECT_EQ(partial["termination"]["reason"], "interrupted");
  EXPECT_LT(partial["evaluations"].get<long>(), total - 1);
  ASSERT_EQ(RunToEnd({"tune", spec, "--out", stopped, "--resume"}, &err), 0) << err;
  ExpectSameFiles(ref, stopped, json_files, text_files);
}

// A gradient study killed half-way replays the journaled gradient evaluations
// (none recomputed: the resumed run appends only what the killed one had not
// written) and ends with the uninterrupted run's files.
TEST_F(Resume, GradientStudyKilledResumesToTheUninterruptedResults) {
  const std::string spec = Write("gradient.json", GradientTuneStudy());
  const std::string ref = dir_ + "/reference", killed = dir_ + "/killed";
  ASSERT_EQ(RunToEnd({"tune", spec, "--out", ref}), 0);
  const long total = LineCount(ref + "/journal.jsonl");
  ASSERT_GT(total, 8);
  long with_gradient = 0;  // SLSQP's line search asks for values only
  for (const std::string& line : JournalEntries(ref + "/journal.jsonl")) {
    with_gradient += json::parse(line).at("result").contains("gradient");
  }
  EXPECT_GT(with_gradient, total / 2);
  EXPECT_EQ(SignalAt({"tune", spec, "--out", killed}, killed + "/journal.jsonl", total / 2, SIGKILL), -SIGKILL);
  const long written = LineCount(killed + "/journal.jsonl") - 1;
  std::string err;
  ASSERT_EQ(RunToEnd({"tune", spec, "--out", killed, "--resume"}, &err), 0) << err;
  EXPECT_NE(err.find("journal: " + std::to_string(written) + " replayed + " + std::to_string(total - 1 - written) +
                     " new"),
            std::string::npos)
      << err;
  ExpectSameFiles(ref, killed, {"result.json", "best_spec.json"}, {"history.csv", "journal.jsonl"});
}

// The two scenarios of each gradient evaluation run side by side on 2
// threads: the same numbers as on 1 (only `threads` differs).
TEST_F(Resume, GradientStudyGivesTheSameResultsOnOneAndTwoThreads) {
  std::vector<std::string> outs;
  for (int threads : {1, 2}) {
    const std::string spec = Write("gradient" + std::to_string(threads) + ".json", GradientTuneStudy(threads));
    outs.push_back(dir_ + "/g" + std::to_string(threads));
    ASSERT_EQ(RunToEnd({"tune", spec, "--out", outs.back()}), 0);
  }
  EXPECT_EQ(ReadText(outs[0] + "/history.csv"), ReadText(outs[1] + "/history.csv"));
  EXPECT_EQ(JournalEntries(outs[0] + "/journal.jsonl"), JournalEntries(outs[1] + "/journal.jsonl"));
  json a = json::parse(ReadText(outs[0] + "/result.json")), b = json::parse(ReadText(outs[1] + "/result.json"));
  for (json* r : {&a, &b}) {
    r->erase("wall_time_s");
    r->erase("provenance");
    (*r)["optimizer"].erase("threads");
    (*r)["optimizer"].erase("threads_used");
  }
  EXPECT_EQ(a, b);
}

}  // namespace resume_test
