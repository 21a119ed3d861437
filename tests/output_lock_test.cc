// One study at a time per output folder (output_lock.h): a second lock on a
// held folder is refused naming the holder, the lock goes with its holder,
// and a second `tune` into a running study's folder exits 2 and changes
// nothing of the first one's files.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <map>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "scaratune/outputs/output_lock.h"
#include "test_util.h"

namespace output_lock_test {

using nlohmann::json;
using scaratune::OutputBusyError;
using scaratune::OutputLock;

class OutputLockTest : public scaratune_test::CliTest {};

TEST_F(OutputLockTest, ASecondLockOnAHeldFolderIsRefusedNamingTheHolder) {
  const std::string out = dir_ + "/out";
  {
    const OutputLock first(out, "tune");
    try {
      const OutputLock second(out, "pareto");
      ADD_FAILURE() << "a second lock on a held folder was taken";
    } catch (const OutputBusyError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("pid " + std::to_string(::getpid())), std::string::npos) << what;
      EXPECT_NE(what.find("scaratune tune"), std::string::npos) << what;
      EXPECT_NE(what.find(out), std::string::npos) << what;
    }
  }
  EXPECT_NO_THROW(OutputLock again(out, "tune"));  // released with its holder
}

TEST_F(OutputLockTest, TheLockDiesWithItsProcess) {
  const std::string out = dir_ + "/out";
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const OutputLock held(out, "tune");
    const char byte = 1;
    if (::write(ready[1], &byte, 1) != 1) ::_exit(1);
    ::pause();  // killed below, lock still held
    ::_exit(0);
  }
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1) << "the child did not take the lock";
  EXPECT_THROW(OutputLock busy(out, "probe"), OutputBusyError);
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  EXPECT_NO_THROW(OutputLock after(out, "tune"));
  ::close(ready[0]);
  ::close(ready[1]);
}

// pareto and robustness take the same lock: with the folder held (here by this
// process, as a running study would hold it), each exits 2 naming the holder and
// leaves the folder as it was, byte for byte; released, each runs there.
TEST_F(OutputLockTest, ParetoAndRobustnessOnAHeldFolderExit2AndChangeNothing) {
  const json study = {
      {"name", "lock_others"},
      {"simulation", {{"duration", 0.2}, {"output_step", 0.01}, {"rtol", 1e-6}, {"atol", 1e-9}}},
      {"scenarios", json::array({{{"name", "step"}, {"reference", {{"type", "step"}, {"target", {0, 1}}}}}})},
      {"controllers", json::array({{{"name", "bs"}, {"type", "backstepping"}, {"k1", {20, 20}}, {"k2", {200, 200}}}})},
      {"tuning",
       {{"parameters", json::array({{{"path", "/controllers/0/k1/1"}, {"lower", 5}, {"upper", 100}, {"scale", "log"}}})},
        {"optimizer", {{"algorithm", "LN_COBYLA"}, {"max_evaluations", 6}}},
        {"threads", 1}}},
      {"pareto", {{"objectives", json::array({{{"metric", "ise"}, {"joint", 2}}, {{"metric", "peak_torque"}, {"joint", 2}}})},
                  {"points", 2}}},
      {"uncertainty", {{"samples", 2}, {"seed", 1}, {"parameters", json::array({{{"path", "/plant/inertia_scale"},
                                                                                   {"distribution", "uniform"},
                                                                                   {"min", 0.9}, {"max", 1.1}}})}}}};
  Write("lock_others.json", study.dump());
  const std::string out = dir_ + "/out";
  std::filesystem::create_directories(out);
  scaratune_test::WriteText(out + "/keep.txt", "the first study's file\n");
  for (const char* command : {"pareto", "robustness"}) {
    SCOPED_TRACE(command);
    std::map<std::string, std::string> before;
    {
      const OutputLock held(out, "tune");
      before = scaratune_test::Snapshot(out);
      const scaratune_test::CliResult r = Run(std::string(command) + " lock_others.json --out out");
      EXPECT_EQ(r.code, 2) << r.err;
      EXPECT_NE(r.err.find("is in use by another study"), std::string::npos) << r.err;
      EXPECT_NE(r.err.find("pid " + std::to_string(::getpid())), std::string::npos) << r.err;
      EXPECT_EQ(scaratune_test::Snapshot(out), before) << "the held folder changed";
    }
    const scaratune_test::CliResult free = Run(std::string(command) + " lock_others.json --out out");
    EXPECT_EQ(free.code, 0) << free.err;
  }
}

TEST_F(OutputLockTest, ASecondTuneOnARunningStudysFolderExits2AndChangesNothing) {
  // A study of a few seconds (backstepping step, 400 evaluations).
  const json study = {
      {"name", "lock_study"},
      {"simulation", {{"duration", 0.5}, {"output_step", 0.01}, {"rtol", 1e-8}, {"atol", 1e-11}}},
      {"scenarios", json::array({{{"name", "step"}, {"reference", {{"type", "step"}, {"target", {1, 1}}}}}})},
      {"controllers", json::array({{{"name", "bs"}, {"type", "backstepping"}}})},
      {"tuning",
       {{"parameters", json::array({{{"path", "/controllers/0/k1/0"}, {"lower", 5}, {"upper", 5000}, {"scale", "log"}}})},
        {"objective", json::array({{{"metric", "itae"}, {"scenario", "step"}}})},
        {"optimizer", {{"algorithm", "GN_DIRECT_L"}, {"max_evaluations", 400}}},
        {"threads", 1}}}};
  const std::string spec = Write("lock_study.json", study.dump());
  const std::string first_log = dir_ + "/first.log";
  const std::string first = "cd " + scaratune_test::Quote(dir_) + " && exec " + scaratune_test::Quote(SCARATUNE_CLI) +
                            " tune lock_study.json --out out >/dev/null 2>" + scaratune_test::Quote(first_log);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::execl("/bin/sh", "sh", "-c", first.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const std::string journal = dir_ + "/out/journal.jsonl";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (scaratune_test::Lines(scaratune_test::ReadText(journal)).size() < 3 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const scaratune_test::CliResult second = Run("tune lock_study.json --out out");
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << scaratune_test::ReadText(first_log);
  EXPECT_EQ(second.code, 2) << second.err;
  EXPECT_NE(second.err.find("is in use by another study"), std::string::npos) << second.err;
  EXPECT_NE(second.err.find("pid "), std::string::npos) << second.err;
  // The first study's journal is whole: its header and one line per evaluation it reports.
  const json result = json::parse(scaratune_test::ReadText(dir_ + "/out/result.json"));
  const long evaluations = result.at("evaluations").get<long>();
  EXPECT_EQ(static_cast<long>(scaratune_test::Lines(scaratune_test::ReadText(journal)).size()), evaluations + 2)
      << "header + baseline + evaluations";
}

}  // namespace output_lock_test
