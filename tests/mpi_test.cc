// Studies under mpirun (cluster.h), on localhost, each run bounded by
// `timeout`: the result files of tune (NLopt and pagmo), pareto and
// robustness are byte-identical (timing and thread-count fields masked), journals included,
// without mpirun and with -np 1, 2 and 3 at 1 or 2 threads per rank; a worker killed with SIGKILL ends the job naming the rank, and
// --resume under another rank count gives the uninterrupted result, as after
// SIGTERM to mpirun; a killed worker's partial files say "interrupted"; a rank
// that reads another study file is refused before any evaluation. Skipped
// when this build has no MPI or mpirun is missing.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/cluster.h"
#include "test_util.h"

namespace mpi_test {

namespace fs = std::filesystem;
using nlohmann::json;
using scaratune_test::Quote;
using scaratune_test::ReadText;

// Localhost only, as root if need be, more ranks than cores; 120 s at most.
// In the sanitized build (scripts/harden) LeakSanitizer is off in the ranks:
// Open MPI unloads its components in MPI_Finalize, and the allocations they keep
// to the end are then leaks of unknown modules that no suppression can name.
const char* kMpirun =
    "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ASAN_OPTIONS=\"$ASAN_OPTIONS:detect_leaks=0\" "
    "timeout -k 5 120 mpirun --oversubscribe --mca btl self,vader --bind-to none";

bool HaveMpirun() { return std::system("command -v mpirun >/dev/null 2>&1") == 0; }

// Timing and thread counts (also in the study as read) are what a run may change.
std::string Masked(const std::string& text) {
  static const std::regex timing("\"(wall_time_s|threads_used|threads)\": [-0-9.eE+]+");
  return std::regex_replace(text, timing, "\"$1\": 0");
}

// The journal's evaluation lines (its header dropped), sorted.
std::string SortedLines(const std::string& text) {
  std::vector<std::string> lines = scaratune_test::Lines(text);
  if (!lines.empty()) lines.erase(lines.begin());
  std::sort(lines.begin(), lines.end());
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

// Two scenarios (so one candidate's runs spread too) and a constraint;
// one start, so the evaluation order is the study's own.
json Study(int threads, double k2_upper = 5000) {
  return {{"name", "mpi_study"},
          {"simulation", {{"duration", 0.5}, {"output_step", 0.01}, {"rtol", 1e-8}, {"atol", 1e-11}}},
          {"scenarios", json::array({{{"name", "a"}, {"reference", {{"type", "step"}, {"target", {0, 1}}}}},
                                     {{"name", "b"}, {"reference", {{"type", "step"}, {"target", {0.5, -0.5}}}}}})},
          {"controllers", json::array({{{"name", "bs"}, {"type", "backstepping"}, {"k1", {20, 20}}, {"k2", {2000, 2000}}}})},
          {"tuning",
           {{"parameters", json::array({{{"path", "/controllers/0/k1/0"}, {"lower", 5}, {"upper", 100}, {"scale", "log"}},
                                        {{"path", "/controllers/0/k2/0"}, {"lower", 200}, {"upper", k2_upper}, {"scale", "log"}}})},
            {"objective", json::array({{{"metric", "ise"}, {"joint", "sum"}, {"scenario", {"a", "b"}}}})},
            {"constraints", json::array({{{"metric", "overshoot"}, {"joint", "max"}, {"max", 5}, {"scenario", "b"}}})},
            {"optimizer", {{"algorithm", "LN_COBYLA"}, {"max_evaluations", 120}, {"seed", 7}}},
            {"threads", threads}}}};
}

class Mpi : public scaratune_test::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    if (!scaratune::HaveMpi() || !HaveMpirun()) GTEST_SKIP() << "built without MPI or no mpirun";
  }

  // Runs `command` in the test folder; returns the exit status, stderr in *err.
  int Shell(const std::string& command, std::string* err = nullptr) {
    const std::string err_path = dir_ + "/stderr.txt";
    const int status = std::system(("cd " + Quote(dir_) + " && " + command + " >/dev/null 2>" + Quote(err_path)).c_str());
    if (err) *err = ReadText(err_path);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string Cli() const { return Quote(SCARATUNE_CLI); }
  std::string Mpirun(int np) const { return std::string(kMpirun) + " -np " + std::to_string(np) + " "; }

  void KillAWorkerThenResume(const json& optimizer);

  // Every file of a tune's folder that the README calls identical; the journal
  // as a set of evaluation lines (journal.h: restarts side by side interleave
  // their lines, and a resumed journal has the killed run's lines first; its
  // header's study hash covers `threads`, which a variant's file changes).
  void ExpectSameResults(const std::string& a, const std::string& b) {
    for (const char* f : {"result.json", "best_spec.json", "history.csv", "best_gains.csv", "journal.jsonl"}) {
      ASSERT_TRUE(fs::exists(dir_ + "/" + a + "/" + f)) << a << "/" << f;
      ASSERT_TRUE(fs::exists(dir_ + "/" + b + "/" + f)) << b << "/" << f;
      std::string x = Masked(ReadText(dir_ + "/" + a + "/" + f)), y = Masked(ReadText(dir_ + "/" + b + "/" + f));
      if (std::string(f) == "journal.jsonl") x = SortedLines(x), y = SortedLines(y);
      EXPECT_EQ(x, y) << f << ": " << a << " vs " << b;
    }
  }

  // Starts `job` in the test folder (stderr to job.err); returns its pid.
  pid_t Start(const std::string& job) {
    const pid_t child = ::fork();
    if (child == 0) {
      const std::string cmd = "cd " + Quote(dir_) + " && exec " + job + " >/dev/null 2>job.err";
      ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    return child;
  }

  // Waits until `journal` has `lines` lines (60 s at most).
  void AwaitJournal(const std::string& journal, std::size_t lines) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (scaratune_test::Lines(ReadText(journal)).size() < lines && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }

  // The partial files of an interrupted tune: status "interrupted", as many
  // evaluations in history.csv (after its header) as result.json says, fewer
  // than the `budget`, and each of them in the journal (after its header and the
  // baseline's line; lines of evaluations in flight may follow).
  void ExpectInterruptedFiles(const std::string& folder, long budget) {
    const std::string d = dir_ + "/" + folder + "/";
    ASSERT_TRUE(fs::exists(d + "result.json")) << ReadText(dir_ + "/job.err");
    const json result = json::parse(ReadText(d + "result.json"));
    EXPECT_EQ(result["status"], "interrupted");
    const long evaluations = result["evaluations"].get<long>();
    EXPECT_GT(evaluations, 0);
    EXPECT_LT(evaluations, budget);
    EXPECT_EQ(static_cast<long>(scaratune_test::Lines(ReadText(d + "history.csv")).size()), evaluations + 1);
    EXPECT_EQ(result["history"].size(), static_cast<std::size_t>(evaluations));
    for (const json& h : result["history"]) {
      EXPECT_FALSE(h.contains("failure") && h["failure"].get<std::string>().find("not evaluated") != std::string::npos)
          << "a candidate that never ran counted as an evaluation: " << h.dump();
    }
    EXPECT_GE(static_cast<long>(scaratune_test::Lines(ReadText(d + "journal.jsonl")).size()), evaluations + 2);
  }
};

// The sanitized build's MPI case (scripts/harden): a short study (0.05 s runs,
// 10 COBYLA evaluations; then 3 pagmo pso_gen generations of 8, one batch each)
// under mpirun -np 2 and 3 gives the plain run's files, journal included.
TEST_F(Mpi, ShortStudiesGiveThePlainFilesOnTwoAndThreeRanks) {
  json study = Study(1);
  study["simulation"]["duration"] = 0.05;
  study["simulation"]["rtol"] = 1e-6;
  study["simulation"]["atol"] = 1e-9;
  study["tuning"]["optimizer"]["max_evaluations"] = 10;
  Write("s.json", study.dump(2));
  study["tuning"]["optimizer"] = {{"library", "pagmo"}, {"algorithm", "pso_gen"}, {"population", 8},
                                  {"generations", 2}, {"seed", 3}};
  Write("p.json", study.dump(2));
  std::string err;
  for (const char* spec : {"s.json", "p.json"}) {
    SCOPED_TRACE(spec);
    const std::string plain = std::string("plain_") + spec;
    ASSERT_EQ(Shell(Cli() + " tune " + spec + " --out " + plain, &err), 0) << err;
    for (int np : {2, 3}) {
      const std::string out = "np" + std::to_string(np) + "_" + spec;
      ASSERT_EQ(Shell(Mpirun(np) + Cli() + " tune " + spec + " --out " + out, &err), 0) << out << ": " << err;
      EXPECT_NE(err.find("mpi: " + std::to_string(np) + " ranks"), std::string::npos) << err;
      ExpectSameResults(plain, out);
    }
  }
}

TEST_F(Mpi, TuneGivesTheSameFilesOnAnyRankAndThreadCount) {
  Write("t1.json", Study(1).dump(2));
  fs::create_directories(dir_ + "/two");  // the same file name: results record it
  scaratune_test::WriteText(dir_ + "/two/t1.json", Study(2).dump(2));
  std::string err;
  ASSERT_EQ(Shell(Cli() + " tune t1.json --out plain", &err), 0) << err;
  struct Variant {
    int np;
    const char* folder;  // of t1.json
    const char* out;
  };
  for (const Variant& v : {Variant{1, ".", "np1"}, Variant{2, ".", "np2"}, Variant{3, ".", "np3"},
                           Variant{2, "two", "np2_threads2"}}) {
    const std::string command = "cd " + std::string(v.folder) + " && " + Mpirun(v.np) + Cli() + " tune t1.json --out " +
                                dir_ + "/" + v.out;
    ASSERT_EQ(Shell(command, &err), 0) << v.out << ": " << err;
    if (v.np > 1) EXPECT_NE(err.find("mpi: " + std::to_string(v.np) + " ranks"), std::string::npos) << err;
    ExpectSameResults("plain", v.out);
  }
}

// A pagmo generation is one batch: 16 candidates x 2 scenarios = 32 requests,
// handed out in chunks of several requests, most ranks taking several chunks.
TEST_F(Mpi, PagmoTuneGivesTheSameFilesOnOneTwoAndThreeRanks) {
  json study = Study(1);
  study["tuning"]["optimizer"] = {{"library", "pagmo"}, {"algorithm", "gaco"}, {"population", 16},
                                  {"generations", 4}, {"seed", 3}};
  Write("g.json", study.dump(2));
  std::string err;
  ASSERT_EQ(Shell(Cli() + " tune g.json --out plain", &err), 0) << err;
  for (int np : {1, 2, 3}) {
    const std::string out = "np" + std::to_string(np);
    ASSERT_EQ(Shell(Mpirun(np) + Cli() + " tune g.json --out " + out, &err), 0) << out << ": " << err;
    ExpectSameResults("plain", out);
  }
}

// The most batches rank 0 spread at once, from its `mpi:` line.
long MostBatchesAtOnce(const std::string& err) {
  std::smatch m;
  static const std::regex line("at most ([0-9]+) batches at once");
  return std::regex_search(err, m, line) ? std::stol(m[1]) : -1;
}

// Restarts are independent searches: under mpirun they run side by side,
// their single candidates on different ranks, with the same files.
TEST_F(Mpi, NloptRestartsRunSideBySideOnTheRanksWithTheSameFiles) {
  json study = Study(1);
  study["tuning"]["optimizer"]["restarts"] = 4;
  study["tuning"]["optimizer"]["max_evaluations"] = 80;
  study["scenarios"].erase(1);
  study["tuning"]["objective"][0]["scenario"] = "a";
  study["tuning"]["constraints"][0]["scenario"] = "a";
  study["tuning"]["constraints"][0]["joint"] = 2;  // joint 1 of "a" does not move
  Write("r.json", study.dump(2));
  std::string err;
  ASSERT_EQ(Shell(Cli() + " tune r.json --out plain", &err), 0) << err;
  for (int np : {2, 3}) {
    const std::string out = "np" + std::to_string(np);
    ASSERT_EQ(Shell(Mpirun(np) + Cli() + " tune r.json --out " + out, &err), 0) << out << ": " << err;
    EXPECT_EQ(MostBatchesAtOnce(err), np) << err;
    ExpectSameResults("plain", out);
  }
}

TEST_F(Mpi, ParetoGivesTheSameFrontOnOneAndThreeRanks) {
  json study = Study(1);
  study["tuning"]["optimizer"]["max_evaluations"] = 30;
  study["pareto"] = {{"objectives", json::array({{{"metric", "ise"}, {"joint", "sum"}, {"scenario", {"a", "b"}}},
                                                 {{"metric", "peak_torque"}, {"joint", "max"}, {"scenario", {"a", "b"}}}})},
                     {"points", 3}};
  Write("p.json", study.dump(2));
  std::string err;
  ASSERT_EQ(Shell(Cli() + " pareto p.json --out plain", &err), 0) << err;
  ASSERT_EQ(Shell(Mpirun(3) + Cli() + " pareto p.json --out np3", &err), 0) << err;
  EXPECT_EQ(MostBatchesAtOnce(err), 3) << err;  // the anchors, then the levels, side by side
  for (const char* f : {"pareto.json", "front.csv", "journal.jsonl"}) {
    ASSERT_TRUE(fs::exists(dir_ + "/plain/" + f)) << f;
    ASSERT_TRUE(fs::exists(dir_ + "/np3/" + f)) << f;
    std::string x = Masked(ReadText(dir_ + "/plain/" + f)), y = Masked(ReadText(dir_ + "/np3/" + f));
    if (std::string(f) == "journal.jsonl") x = SortedLines(x), y = SortedLines(y);  // sub-runs side by side
    EXPECT_EQ(x, y) << f;
  }
  for (const auto& e : fs::directory_iterator(dir_ + "/plain/front")) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(ReadText(e.path().string()), ReadText(dir_ + "/np3/front/" + name)) << name;
  }
}

// 100 samples x 2 scenarios in two batches of whole samples.
TEST_F(Mpi, RobustnessGivesTheSameFilesOnOneAndThreeRanks) {
  json study = Study(1);
  study.erase("tuning");
  study["uncertainty"] = {
      {"samples", 100}, {"sampling", "lhs"}, {"seed", 5},
      {"parameters", json::array({{{"path", "/plant/inertia_scale"}, {"distribution", "uniform"}, {"min", 0.8}, {"max", 1.2}},
                                  {{"path", "/plant/viscous_friction/0"}, {"distribution", "uniform"}, {"min", 0.0}, {"max", 0.05}}})}};
  Write("r.json", study.dump(2));
  std::string err;
  ASSERT_EQ(Shell(Cli() + " robustness r.json --out plain", &err), 0) << err;
  ASSERT_EQ(Shell(Mpirun(3) + Cli() + " robustness r.json --out np3 --threads 2", &err), 0) << err;
  EXPECT_NE(err.find("mpi: 3 ranks"), std::string::npos) << err;
  for (const char* f : {"robustness.json", "samples.csv"}) {
    EXPECT_EQ(Masked(ReadText(dir_ + "/plain/" + f)), Masked(ReadText(dir_ + "/np3/" + f))) << f;
  }
}

// Robust tuning: each candidate is 8 samples x 2 scenarios, so the workers
// rebuild the candidate task with its sampled studies from its description.
TEST_F(Mpi, RobustTuneGivesTheSameFilesOnOneAndTwoRanks) {
  json study = Study(1);
  study["uncertainty"] = {
      {"samples", 8}, {"seed", 5},
      {"parameters", json::array({{{"path", "/plant/inertia_scale"}, {"distribution", "uniform"}, {"min", 0.8}, {"max", 1.2}}})}};
  study["tuning"]["objective"][0]["over"] = "uncertainty";
  study["tuning"]["objective"][0]["statistic"] = "quantile";
  study["tuning"]["objective"][0]["q"] = 0.9;
  study["tuning"]["constraints"].push_back(
      {{"scenario", {"a", "b"}}, {"over", "uncertainty"}, {"statistic", "failure_rate"}, {"max", 0.1}});
  study["tuning"]["optimizer"]["max_evaluations"] = 40;
  Write("u.json", study.dump(2));
  std::string err;
  ASSERT_EQ(Shell(Cli() + " tune u.json --out plain", &err), 0) << err;
  ASSERT_EQ(Shell(Mpirun(2) + Cli() + " tune u.json --out np2", &err), 0) << err;
  EXPECT_NE(err.find("mpi: 2 ranks"), std::string::npos) << err;
  ExpectSameResults("plain", "np2");
  EXPECT_EQ(json::parse(ReadText(dir_ + "/np2/result.json"))["best"]["uncertain_values"].size(), 3u);
}

TEST_F(Mpi, ARankThatReadsAnotherStudyIsRefusedBeforeAnyEvaluation) {
  Write("same.json", Study(1).dump(2));
  fs::create_directories(dir_ + "/rank1");
  scaratune_test::WriteText(dir_ + "/rank1/same.json", Study(1, 6000).dump(2));  // one bound differs on "another node"
  // Rank 1 starts in its own folder, as on a node with another copy of the file.
  const std::string launch = Mpirun(2) + "sh -c 'if [ \"$OMPI_COMM_WORLD_RANK\" = 1 ]; then cd rank1; out=../out; "
                             "else out=out; fi; exec " + std::string(SCARATUNE_CLI) + " tune same.json --out $out'";
  std::string err;
  EXPECT_EQ(Shell(launch, &err), 2) << err;
  EXPECT_NE(err.find("rank 1"), std::string::npos) << err;
  EXPECT_NE(err.find("read a different study"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir_ + "/out/journal.jsonl")) << "nothing may run before the ranks agree";
}

// `optimizer` must spend its whole budget of 600 (COBYLA stops at ~85 here).
void Mpi::KillAWorkerThenResume(const json& optimizer) {
  json study = Study(1);
  study["tuning"]["optimizer"] = optimizer;
  Write("k.json", study.dump(2));
  std::string err;
  ASSERT_EQ(Shell(Cli() + " tune k.json --out plain", &err), 0) << err;

  // Three seconds (Open MPI waits them whole) between its SIGTERM and its SIGKILL, so that rank 0's
  // partial files are written on a loaded machine too (README "Faults").
  const std::string job = Mpirun(2) + "--mca odls_base_sigkill_timeout 3 sh -c 'echo $$ > pid.$OMPI_COMM_WORLD_RANK; exec " +
                          std::string(SCARATUNE_CLI) + " tune k.json --out killed'";
  const pid_t child = Start(job);
  ASSERT_GE(child, 0);
  const std::string journal = dir_ + "/killed/journal.jsonl";
  AwaitJournal(journal, 60);
  const int worker = std::atoi(ReadText(dir_ + "/pid.1").c_str());
  ASSERT_GT(worker, 0);
  ::kill(worker, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const std::string job_err = ReadText(dir_ + "/job.err");
  EXPECT_NE(job_err.find("rank 1 (pid " + std::to_string(worker)), std::string::npos) << job_err;
  EXPECT_NE(job_err.find("died; the MPI job ends"), std::string::npos) << job_err;
  EXPECT_LT(scaratune_test::Lines(ReadText(journal)).size(), 600u) << "the job went on after the worker died";
  ExpectInterruptedFiles("killed", 600);

  ASSERT_EQ(Shell(Mpirun(3) + Cli() + " tune k.json --out killed --resume", &err), 0) << err;
  ExpectSameResults("plain", "killed");
}

// SIGTERM to mpirun (a batch system's time limit) ends the job with every
// finished evaluation in the journal, and --resume with another rank count gives
// the uninterrupted files (README "Faults"). The partial files are written "if
// the second allows": where rank 0 got them out before Open MPI's SIGKILL, they
// say "interrupted" and count only evaluations that ran.
TEST_F(Mpi, SigtermToMpirunKeepsTheJournalAndTheStudyResumes) {
  // A budget that outlasts mpirun's passing on of the signal: with 600 evaluations
  // (about 1 s on a quiet machine) the study had ended before the ranks saw it.
  constexpr long kBudget = 4000;
  json study = Study(1);
  study["tuning"]["optimizer"] = {{"algorithm", "GN_ISRES"}, {"max_evaluations", kBudget}, {"seed", 7}};
  Write("t.json", study.dump(2));
  std::string err;
  ASSERT_EQ(Shell(Cli() + " tune t.json --out plain", &err), 0) << err;
  const pid_t child = Start(Mpirun(2) + Cli() + " tune t.json --out termed");
  ASSERT_GT(child, 0);
  const std::string journal = dir_ + "/termed/journal.jsonl";
  AwaitJournal(journal, 60);
  ::kill(child, SIGTERM);  // timeout(1) in front of mpirun passes it on
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << ReadText(dir_ + "/job.err");
  EXPECT_LT(scaratune_test::Lines(ReadText(journal)).size(), static_cast<std::size_t>(kBudget) + 2)
      << "the job went on after SIGTERM";
  if (fs::exists(dir_ + "/termed/result.json")) ExpectInterruptedFiles("termed", kBudget);
  ASSERT_EQ(Shell(Mpirun(3) + Cli() + " tune t.json --out termed --resume", &err), 0) << err;
  ExpectSameResults("plain", "termed");
}

TEST_F(Mpi, AKilledWorkerEndsTheJobAndTheStudyResumesUnderAnotherRankCount) {
  KillAWorkerThenResume({{"algorithm", "GN_ISRES"}, {"max_evaluations", 600}, {"seed", 7}});
}

// The same with restarts side by side: the batches queued by rank 0's job
// threads are cancelled, the jobs end, and the resumed study is the same.
TEST_F(Mpi, AKilledWorkerEndsAStudyOfRestartsSideBySide) {
  KillAWorkerThenResume({{"algorithm", "GN_DIRECT_L"}, {"max_evaluations", 600}, {"restarts", 4}});
}

}  // namespace mpi_test
