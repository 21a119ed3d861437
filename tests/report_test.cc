// Console tables, warnings and figure scripts of `simulate` (report.h).
#include "scaratune/outputs/report.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/core/version.h"
#include "scaratune/evaluation/runs.h"
#include "scaratune/study/spec.h"

namespace scaratune {
namespace report_test {

using nlohmann::json;

// A saturated step (2 N·m on joint 1, 3 N·m on joint 2) and an unlimited
// cosine, each with the paper's hybrid and a soft backstepping controller.
Study TwoScenarios() {
  return ParseStudy(json::parse(R"({
    "name": "report_test",
    "simulation": {"duration": 0.1, "output_step": 0.01},
    "scenarios": [
      {"name": "sat", "reference": {"type": "step"}, "torque_limit": [2, 3]},
      {"name": "track", "reference": {"type": "cosine"}}],
    "controllers": [{"type": "hybrid"},
                    {"type": "backstepping", "name": "soft", "k1": 20, "k2": 400}]})"),
                    "report_test.json");
}

const Figure* Find(const std::vector<Figure>& figures, const std::string& file) {
  for (const Figure& f : figures) {
    if (f.file == file) return &f;
  }
  return nullptr;
}

// Results name the commit they came from: the build reads the revision at
// every build, not once at configure time.
TEST(ReportProvenance, TheRevisionIsTheCheckoutsHead) {
  if (std::string(GitRevision()) == "unknown") GTEST_SKIP() << "not built from a git checkout";
  const std::string command = std::string("git -C ") + SCARATUNE_SOURCE_DIR + " rev-parse --short HEAD 2>/dev/null";
  std::string head;
  if (FILE* pipe = ::popen(command.c_str(), "r")) {
    char buf[64] = {0};
    if (std::fgets(buf, sizeof buf, pipe)) head = buf;
    ::pclose(pipe);
  }
  while (!head.empty() && (head.back() == '\n' || head.back() == ' ')) head.pop_back();
  if (head.empty()) GTEST_SKIP() << "no git here";
  EXPECT_EQ(GitRevision(), head) << "rebuild: the binary names another commit than the checkout's";
  EXPECT_EQ(Provenance(TwoScenarios()).at("git_revision"), head);
}

TEST(ReportFigures, TorqueFiguresDrawTheLimitAndTrackingShowsErrorsFirst) {
  const Study study = TwoScenarios();
  const std::vector<RunRecord> runs = SimulateStudy(study, 1);
  const std::vector<Figure> figures = SimulationFigures(study, runs, "/out");
  std::vector<std::string> files;
  for (const Figure& f : figures) files.push_back(f.file);
  const std::vector<std::string> expected = {"sat_q1.png",     "sat_q2.png",   "sat_tau1.png",  "sat_tau2.png",
                                             "track_e1.png",   "track_e2.png", "track_q1.png",  "track_q2.png",
                                             "track_tau1.png", "track_tau2.png"};
  EXPECT_EQ(files, expected);
  // gnuplot gets each joint's own limit, both signs, and the applied torque column of every run.
  const Figure* tau1 = Find(figures, "sat_tau1.png");
  const Figure* tau2 = Find(figures, "sat_tau2.png");
  ASSERT_TRUE(tau1 && tau2);
  EXPECT_NE(tau1->commands.find(", 2 with lines"), std::string::npos) << tau1->commands;
  EXPECT_NE(tau1->commands.find(", -2 with lines"), std::string::npos) << tau1->commands;
  EXPECT_NE(tau2->commands.find(", 3 with lines"), std::string::npos) << tau2->commands;
  EXPECT_NE(tau2->commands.find(", -3 with lines"), std::string::npos) << tau2->commands;
  for (const char* csv : {"'/out/sat__hybrid.csv' using 1:8 ", "'/out/sat__soft.csv' using 1:8 "}) {
    EXPECT_NE(tau1->commands.find(csv), std::string::npos) << csv << "\n" << tau1->commands;
  }
  EXPECT_NE(tau2->commands.find("'/out/sat__soft.csv' using 1:9 "), std::string::npos) << tau2->commands;
  // No limit, no limit line.
  EXPECT_EQ(Find(figures, "track_tau1.png")->commands.find("torque limit"), std::string::npos);
  // The reference comes first (drawn under the curves) and wide.
  const std::string& q1 = Find(figures, "track_q1.png")->commands;
  const std::size_t plot = q1.find("plot ");
  ASSERT_NE(plot, std::string::npos);
  EXPECT_EQ(q1.find("using 1:6 with lines lw 7", plot), q1.find("using 1:", plot)) << q1;
  // Legends below the plot, off the curves.
  for (const Figure& f : figures) EXPECT_NE(f.commands.find("set key below"), std::string::npos) << f.file;
}

TEST(ReportTables, ColumnsFollowTheReferenceTypeWithUnits) {
  const Study study = TwoScenarios();
  const std::vector<RunRecord> runs = SimulateStudy(study, 1);
  const std::string table = MetricsTable(study, runs);
  const std::size_t track = table.find("scenario track");
  ASSERT_NE(track, std::string::npos) << table;
  const std::string step_part = table.substr(0, track), track_part = table.substr(track);
  for (const char* h : {"rise [s]", "settle [s]", "over [%]", "peak tau [N m]", "at limit [%]", "reversals [1/s]"}) {
    EXPECT_NE(step_part.find(h), std::string::npos) << h << "\n" << table;
  }
  for (const char* h : {"max|e| [rad]", "IAE [rad s]", "ISE [rad2 s]", "peak tau [N m]", "energy [N2 m2 s]"}) {
    EXPECT_NE(track_part.find(h), std::string::npos) << h << "\n" << table;
  }
  for (const char* h : {"rise [s]", "settle [s]", "over [%]", "at limit [%]"}) {
    EXPECT_EQ(track_part.find(h), std::string::npos) << h << "\n" << table;
  }
}

// A robot plant's joints go by their URDF names in the table and the figures'
// titles; the hand-coded model's by number.
TEST(ReportTables, ARobotsJointsGoByTheirUrdfNames) {
  const Study robot = ParseStudy(json::parse(R"({
    "name": "named_joints",
    "plant": {"robot": "data/robots/scara_flange.urdf"},
    "simulation": {"duration": 0.05, "output_step": 0.01},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [0.2, 0.1]}}],
    "controllers": [{"type": "backstepping", "k1": 20, "k2": 400}]})"),
                                 std::string(SCARATUNE_SOURCE_DIR) + "/named_joints.json");
  EXPECT_EQ(JointLabels(robot.scenarios[0]), (std::vector<std::string>{"joint1", "joint2"}));
  const std::vector<RunRecord> runs = SimulateStudy(robot, 1);
  const std::string table = MetricsTable(robot, runs);
  EXPECT_NE(table.find(" joint  "), std::string::npos) << table;
  EXPECT_NE(table.find(" joint1 "), std::string::npos) << table;
  EXPECT_NE(table.find(" joint2 "), std::string::npos) << table;
  const std::vector<Figure> figures = SimulationFigures(robot, runs, "/out");
  const Figure* q2 = Find(figures, "step_q2.png");
  ASSERT_NE(q2, nullptr);
  EXPECT_NE(q2->commands.find(", joint 2 (joint2)'"), std::string::npos) << q2->commands;

  const Study hand = TwoScenarios();
  EXPECT_EQ(JointLabels(hand.scenarios[0]), (std::vector<std::string>{"1", "2"}));
  EXPECT_NE(MetricsTable(hand, SimulateStudy(hand, 1)).find(" jnt "), std::string::npos);
}

TEST(ReportWarnings, SaturationAndChatteringAboveTheThresholdsOnly) {
  const Study study = TwoScenarios();
  RunMetrics m;
  m.joints[0].saturation_fraction = 0.51;
  m.joints[1].saturation_fraction = 0.5;  // not more than half
  m.joints[0].torque_reversals = 100.0;   // not more than 100 per second
  m.joints[1].torque_reversals = 749.5;
  const std::string w = ActivityWarnings(study, 0, 0, m);
  EXPECT_NE(w.find("sat x hybrid, joint 1: torque at its limit 51 % of the time"), std::string::npos) << w;
  EXPECT_NE(w.find("sat x hybrid, joint 2: torque changes sign 749.5 times per second"), std::string::npos) << w;
  EXPECT_EQ(w.find("joint 1: torque changes sign"), std::string::npos) << w;
  EXPECT_EQ(w.find("joint 2: torque at its limit"), std::string::npos) << w;
  EXPECT_EQ(ActivityWarnings(study, 0, 0, RunMetrics()), "");
}

}  // namespace report_test
}  // namespace scaratune
