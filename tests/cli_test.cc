// The scaratune command line (src/cli/main.cc), run as a separate process:
// exit codes, error lines, and the files `simulate` writes.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "test_util.h"

namespace cli_test {

namespace fs = std::filesystem;
using nlohmann::json;

using scaratune_test::CliResult;
using scaratune_test::Lines;
using scaratune_test::Quote;
using scaratune_test::ReadText;
using scaratune_test::Snapshot;
using scaratune_test::Split;

class Cli : public scaratune_test::CliTest {};

// A small study that runs in well under a second: a disturbed step and the
// paper's tracking reference, the paper's hybrid controller and a soft
// backstepping controller. The horizon is not a multiple of output_step.
const char* kGoodStudy = R"({
  "name": "cli_study",
  "simulation": {"duration": 0.205, "output_step": 0.01},
  "scenarios": [
    {"name": "step", "reference": {"type": "step", "target": [1, 0.5]},
     "disturbances": [{"joint": 2, "start": 0.1, "end": 0.15, "torque": 0.05}]},
    {"name": "track", "reference": {"type": "cosine"}, "initial_state": [0.05, 0, 0, 0]}
  ],
  "controllers": [
    {"type": "hybrid"},
    {"type": "backstepping", "name": "bs_soft", "k1": [20, 20], "k2": [400, 400]}
  ]
})";

// Checks the one-line error report of a rejected input.
void ExpectOneErrorLine(const CliResult& r, const std::string& file, const std::string& pointer) {
  EXPECT_EQ(r.code, 2) << r.err;
  const std::vector<std::string> lines = Lines(r.err);
  ASSERT_EQ(lines.size(), 1u) << "stderr:\n" << r.err;
  EXPECT_EQ(r.err.back(), '\n');
  EXPECT_NE(lines[0].find(file), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find(pointer), std::string::npos) << lines[0];
}

// ---------------------------------------------------------------------------

TEST_F(Cli, ValidateAcceptsTheRepositoryStudies) {
  const fs::path root = fs::path(SCARATUNE_SOURCE_DIR) / "studies";
  std::vector<fs::path> files;
  if (fs::exists(root)) {
    for (const auto& entry : fs::recursive_directory_iterator(root)) {
      if (entry.is_regular_file() && entry.path().extension() == ".json") files.push_back(entry.path());
    }
  }
  if (files.empty()) GTEST_SKIP() << "no study files under " << root;
  for (const fs::path& f : files) {
    const CliResult r = Run("validate " + Quote(f.string()));
    EXPECT_EQ(r.code, 0) << f << ": " << r.err;
    EXPECT_TRUE(r.err.empty()) << f << ": " << r.err;
  }
}

TEST_F(Cli, ValidateAcceptsAGoodStudy) {
  const std::string spec = Write("good.json", kGoodStudy);
  const CliResult r = Run("validate " + Quote(spec));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  // validate simulates nothing and writes nothing.
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_)) names.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"good.json"}));
}

// ---------------------------------------------------------------------------
// Bad input, every failure mode through every command that reads it: exit 2,
// one line on stderr naming the file, the exact JSON pointer (followed by
// ": "), the value found and what was expected; nothing on stdout; nothing
// written: a fresh --out is not created, an existing one keeps its files
// byte for byte.

// Valid for every command (it has a tuning and a pareto block) and quick to
// run. Each bad input replaces one snippet of it, so the snippets are unique.
const char* kBaseStudy = R"({
  "version": 1,
  "name": "base",
  "simulation": {"duration": 0.05, "output_step": 0.01},
  "scenarios": [
    {"name": "step", "reference": {"type": "step", "target": [0, 1]}, "torque_limit": 50}
  ],
  "controllers": [
    {"name": "bs", "type": "backstepping", "k1": [20, 20], "k2": [400, 400]},
    {"name": "pch", "type": "pch", "a": [0.05, 0.0001, 0.0001]}
  ],
  "tuning": {
    "parameters": [{"path": "/controllers/0/k1/1", "lower": 5, "upper": 100}],
    "objective": [{"metric": "ise", "joint": 2, "controller": "bs"}],
    "optimizer": {"algorithm": "LN_BOBYQA", "max_evaluations": 4}
  },
  "pareto": {"objectives": [{"metric": "ise", "joint": 2, "controller": "bs"},
                            {"metric": "peak_torque", "joint": 2, "controller": "bs"}], "points": 2}
}
)";

// A regression file of one case; `spec` relative to the file.
std::string RegressionText(const std::string& spec) {
  return R"({"version": 1, "command": "test",
  "tolerances": {"rtol": 1e-6, "atol": 1e-9},
  "cases": [{"spec": ")" + spec + R"(",
             "expect": [{"scenario": "step", "controller": "bs", "metric": "iae", "joint": 2, "value": 0.5}]}]}
)";
}

struct BadInput {
  std::string name;
  std::string find, replace;  // the edit of the good text
  std::string pointer;  // "" for a syntax error
  std::string shown;  // the value (or key, or position) the message must show
  std::string expected;  // what the message says was expected
};

std::string Edited(const std::string& text, const BadInput& c) {
  const std::size_t at = text.find(c.find);
  EXPECT_NE(at, std::string::npos) << c.find;
  EXPECT_EQ(text.find(c.find, at + 1), std::string::npos) << "not unique: " << c.find;
  std::string out = text;
  return at == std::string::npos ? out : out.replace(at, c.find.size(), c.replace);
}

void PrintTo(const BadInput& c, std::ostream* os) { *os << c.name; }

// Checks the report of a rejected input: exit 2, one line, nothing on stdout.
void ExpectRejected(const CliResult& r, const std::string& file, const BadInput& c, const std::string& command) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  const std::vector<std::string> lines = Lines(r.err);
  ASSERT_EQ(lines.size(), 1u) << "stderr:\n" << r.err;
  const std::string& line = lines[0];
  // In --gtest_output=xml, for the record of what each command told each bad input.
  ::testing::Test::RecordProperty(command, line);
  const std::string where = c.pointer.empty() ? file + ": invalid JSON: " : file + ": " + c.pointer + ": ";
  EXPECT_EQ(line.find("error: " + where), 0u) << "expected \"error: " << where << "...\", got: " << line;
  EXPECT_NE(line.find(c.shown), std::string::npos) << "no " << c.shown << " in: " << line;
  EXPECT_NE(line.find(c.expected), std::string::npos) << "no " << c.expected << " in: " << line;
}

const std::vector<BadInput>& BadStudies() {
  static const std::vector<BadInput> cases = {
      // Malformed JSON: no pointer, the position instead. The missing comma
      // shows at the next key, line 4 column 3.
      {"MalformedJson", R"("name": "base",)", R"("name": "base")", "", "line 4, column 14", "expected '}'"},
      {"NanLiteral", R"("duration": 0.05)", R"("duration": NaN)", "", "line 4, column", "invalid literal"},
      {"InfinityLiteral", R"("duration": 0.05)", R"("duration": -Infinity)", "", "line 4, column", "syntax error"},
      {"OverflowingNumber", R"("duration": 0.05)", R"("duration": 1e999)", "/simulation/duration", "1e999",
       "expected a finite number"},
      {"OverflowingNumberInArray", R"("k1": [20, 20])", R"("k1": [20, -1e999])", "/controllers/0/k1/1", "-1e999",
       "expected a finite number"},
      // Integers are never truncated.
      {"StringForInteger", R"("max_evaluations": 4)", R"("max_evaluations": "100")", "/tuning/optimizer/max_evaluations",
       "\"100\"", "expected an integer"},
      {"FractionForInteger", R"("max_evaluations": 4)", R"("max_evaluations": 10.5)",
       "/tuning/optimizer/max_evaluations", "10.5", "expected an integer"},
      {"NegativeInteger", R"("max_evaluations": 4)", R"("max_evaluations": -1)", "/tuning/optimizer/max_evaluations",
       "-1", "expected an integer in [1, "},
      {"StringForNumber", R"("duration": 0.05)", R"("duration": "0.05")", "/simulation/duration", "\"0.05\"",
       "expected a number"},
      {"UnknownKey", R"("target": [0, 1]})", R"("target": [0, 1], "phase": 0.5})", "/scenarios/0/reference/phase",
       "\"phase\"", "allowed here: target, type"},
      {"MisspeltKey", R"("output_step": 0.01)", R"("output_stp": 0.01)", "/simulation/output_stp", "\"output_stp\"",
       "allowed here: "},
      {"DuplicateKey", R"("output_step": 0.01)", R"("output_step": 0.01, "output_step": 0.02)",
       "/simulation/output_step", "\"output_step\"", "at most once"},
      {"DuplicateKeyInArrayElement", R"({"name": "pch", )", R"({"name": "pch", "name": "pch2", )",
       "/controllers/1/name", "\"name\"", "at most once"},
      {"NegativeDuration", R"("duration": 0.05)", R"("duration": -0.05)", "/simulation/duration", "-0.05",
       "expected a positive number"},
      {"ZeroAtol", R"("output_step": 0.01})", R"("output_step": 0.01, "atol": 0})", "/simulation/atol", "got 0",
       "atol must be a positive finite number"},
      {"NegativeRtol", R"("output_step": 0.01})", R"("output_step": 0.01, "rtol": -1e-6})", "/simulation/rtol",
       "-1e-06", "rtol must be a number in [1e-13, 1)"},
      {"MdNotPositiveDefinite", R"("a": [0.05, 0.0001, 0.0001])", R"("a": [1, 2, 1])", "/controllers/1/a",
       "[[1, 2], [2, 1]]", "need a1 > 0 and a1*a3 - a2^2 > 0"},
      {"ZeroTorqueLimit", R"("torque_limit": 50)", R"("torque_limit": 0)", "/scenarios/0/torque_limit", "got 0",
       "torque_limit must be positive and finite"},
      {"NegativeTorqueLimitOfAJoint", R"("torque_limit": 50)", R"("torque_limit": [50, -1])",
       "/scenarios/0/torque_limit/1", "-1", "torque_limit must be positive and finite"},
      {"ParameterPointsToANonNumber", R"("path": "/controllers/0/k1/1")", R"("path": "/controllers/0/name")",
       "/tuning/parameters/0/path", "\"/controllers/0/name\"", "a pointer to a numeric field"},
      {"ParameterPointsNowhere", R"("path": "/controllers/0/k1/1")", R"("path": "/controllers/0/k3/1")",
       "/tuning/parameters/0/path", "\"/controllers/0/k3/1\"", "a pointer to a numeric field"},
      {"InvertedBounds", R"("lower": 5, "upper": 100)", R"("lower": 100, "upper": 5)", "/tuning/parameters/0/upper",
       "upper 5", "must exceed lower 100"},
      // An array index beyond std::size_t: nlohmann-json's out_of_range must not escape.
      {"ParameterIndexOverflows", R"("path": "/controllers/0/k1/1")", R"("path": "/controllers/99999999999999999999/k1/1")",
       "/tuning/parameters/0/path", "\"/controllers/99999999999999999999/k1/1\"", "a pointer to a numeric field"},
      // The log block (identification logs of simulate).
      {"ZeroLogRate", R"("pareto": {"objectives")", R"("log": {"rate": 0}, "pareto": {"objectives")", "/log/rate",
       "got 0", "expected a positive number of samples per second"},
      {"NegativeLogRate", R"("pareto": {"objectives")", R"("log": {"rate": -1000}, "pareto": {"objectives")",
       "/log/rate", "got -1000", "expected a positive number of samples per second"},
      {"StringLogRate", R"("pareto": {"objectives")", R"("log": {"rate": "1kHz"}, "pareto": {"objectives")",
       "/log/rate", "\"1kHz\"", "expected a number"},
      {"MissingLogRate", R"("pareto": {"objectives")", R"("log": {"dq": true}, "pareto": {"objectives")", "/log/rate",
       "missing", "samples per second"},
      {"InitialPointOutsideBounds", R"("lower": 5,)", R"("lower": 25,)", "/tuning/parameters/0/path",
       "initial value 20.0", "outside [25.0, 100.0]"},
  };
  return cases;
}

class BadStudy : public scaratune_test::CliTest, public ::testing::WithParamInterface<BadInput> {};

// Every command that reads a study file, on the bad study: with an existing
// --out (holding files) and with a fresh one. `bad` and `good` are file names
// in the test folder; `reg` is a regression file naming `bad`.
std::vector<std::string> CommandsOn(const std::string& bad, const std::string& good, const std::string& reg) {
  return {
      "validate " + bad,
      "simulate " + bad + " --out existing",
      "simulate " + bad + " --out fresh",
      "tune " + bad + " --out existing",
      "tune " + bad + " --out fresh/nested",
      "pareto " + bad + " --out existing",
      "pareto " + bad + " --out fresh",
      "compare " + good + " " + bad + " --out existing",
      "compare " + bad + " " + good + " --out fresh",
      "compare " + good + " " + bad,
      "regress --record " + bad + " --out existing/record.json",
      "regress --record " + bad + " --out fresh.json",
      "regress " + reg,
  };
}

// Files a folder of earlier results holds.
void WriteExistingResults(const std::string& dir) {
  fs::create_directories(dir + "/existing/sub");
  scaratune_test::WriteText(dir + "/existing/summary.json", "{\"earlier\": true}\n");
  scaratune_test::WriteText(dir + "/existing/step__bs.csv", "t,q1\n0,0\n");
  scaratune_test::WriteText(dir + "/existing/record.json", "{\"cases\": []}\n");
  scaratune_test::WriteText(dir + "/existing/sub/keep.txt", "keep\n");
}

TEST_P(BadStudy, EveryCommandExitsTwoNamesFilePointerValueAndWritesNothing) {
  const BadInput& c = GetParam();
  const std::string bad = Write("bad.json", Edited(kBaseStudy, c));
  Write("good.json", kBaseStudy);
  Write("bad_regression.json", RegressionText("bad.json"));
  WriteExistingResults(dir_);
  for (const std::string& command : CommandsOn("bad.json", "good.json", "bad_regression.json")) {
    SCOPED_TRACE(command);
    const std::map<std::string, std::string> before = Snapshot(dir_);
    ExpectRejected(Run(command), bad.substr(dir_.size() + 1), c, command);
    EXPECT_EQ(Snapshot(dir_), before) << "the test folder changed";
  }
  // An absolute path is named as given.
  ExpectRejected(Run("validate " + Quote(bad)), bad, c, "validate ABSOLUTE_PATH");
}

INSTANTIATE_TEST_SUITE_P(FailureModes, BadStudy, ::testing::ValuesIn(BadStudies()),
                         [](const ::testing::TestParamInfo<BadInput>& info) { return info.param.name; });

// The controls of the tests above: the good study passes every command, and
// the commands with --out do write into the existing folder.
TEST_F(Cli, TheGoodStudyPassesEveryCommandAndWrites) {
  Write("good.json", kBaseStudy);
  Write("good_regression.json", RegressionText("good.json"));
  WriteExistingResults(dir_);
  for (const std::string& command : CommandsOn("good.json", "good.json", "good_regression.json")) {
    SCOPED_TRACE(command);
    const std::map<std::string, std::string> before = Snapshot(dir_);
    const CliResult r = Run(command);
    const bool regress = command.rfind("regress good", 0) == 0;
    EXPECT_EQ(r.code, regress ? 1 : 0) << r.err;  // the stored iae 0.5 is a miss
    const bool writes = command.find("--out") != std::string::npos;
    EXPECT_EQ(Snapshot(dir_) != before, writes);
  }
  for (const char* fresh : {"fresh", "fresh/nested", "fresh.json"}) EXPECT_TRUE(fs::exists(dir_ + "/" + fresh)) << fresh;
}

// Bad regression files (`regress FILE`): the same report, naming the
// regression file, before any simulation.
const std::vector<BadInput>& BadRegressionFiles() {
  static const std::vector<BadInput> cases = {
      {"MalformedJson", R"("command": "test",)", R"("command": "test")", "", "line 2, column 14", "expected '}'"},
      {"NanLiteral", R"("value": 0.5)", R"("value": NaN)", "", "line 4, column 104", "invalid literal"},
      {"OverflowingNumber", R"("value": 0.5)", R"("value": 1e999)", "/cases/0/expect/0/value", "1e999",
       "expected a finite number"},
      {"StringForNumber", R"("value": 0.5)", R"("value": "0.5")", "/cases/0/expect/0/value", "\"0.5\"",
       "expected a number"},
      {"UnknownKey", R"("command": "test")", R"("comand": "test")", "/comand", "\"comand\"", "allowed here: "},
      {"DuplicateKey", R"("rtol": 1e-6,)", R"("rtol": 1e-6, "rtol": 1e-3,)", "/tolerances/rtol", "\"rtol\"",
       "at most once"},
      {"NegativeTolerance", R"("atol": 1e-9})", R"("atol": -1e-9})", "/tolerances/atol", "-1e-09",
       "expected a non-negative number"},
      {"JointOutOfRange", R"("joint": 2)", R"("joint": 3)", "/cases/0/expect/0/joint", "got 3", "expected 1, 2 or null"},
      {"FractionalJoint", R"("joint": 2)", R"("joint": 1.5)", "/cases/0/expect/0/joint", "1.5", "expected 1, 2 or null"},
      {"MissingJoint", R"("joint": 2, )", "", "/cases/0/expect/0/joint", "missing", "joint 1 or 2"},
      {"VersionTwo", R"("version": 1)", R"("version": 2)", "/version", "got 2", "expected an integer in [1, 1]"},
      {"UnknownScenario", R"("scenario": "step")", R"("scenario": "stpe")", "/cases/0/expect/0/scenario", "\"stpe\"",
       "expected a scenario of good.json"},
      {"UnknownController", R"("controller": "bs")", R"("controller": "sb")", "/cases/0/expect/0/controller",
       "\"sb\"", "expected a controller of good.json"},
      {"UnknownMetric", R"("metric": "iae")", R"("metric": "iea")", "/cases/0/expect/0/metric", "\"iea\"",
       "expected one of rise_time, "},
      {"MissingSpecFile", R"("spec": "good.json")", R"("spec": "nowhere.json")", "/cases/0/spec", "\"nowhere.json\"",
       "expected a study file"},
      {"SpecNotAString", R"("spec": "good.json")", R"("spec": ["good.json"])", "/cases/0/spec", "[\"good.json\"]",
       "expected a string"},
  };
  return cases;
}

class BadRegressionFile : public scaratune_test::CliTest, public ::testing::WithParamInterface<BadInput> {};

TEST_P(BadRegressionFile, RegressExitsTwoNamesFilePointerValue) {
  const BadInput& c = GetParam();
  Write("good.json", kBaseStudy);
  Write("bad_regression.json", Edited(RegressionText("good.json"), c));
  const std::map<std::string, std::string> before = Snapshot(dir_);
  ExpectRejected(Run("regress bad_regression.json"), "bad_regression.json", c, "regress bad_regression.json");
  EXPECT_EQ(Snapshot(dir_), before) << "the test folder changed";
}

INSTANTIATE_TEST_SUITE_P(FailureModes, BadRegressionFile, ::testing::ValuesIn(BadRegressionFiles()),
                         [](const ::testing::TestParamInfo<BadInput>& info) { return info.param.name; });

// `regress` checks every case before simulating any: an error in the last case
// is reported at once, not after the simulations of the cases before it. The
// first case here takes 10^7 RK4 steps (about 20 s of CPU on the development
// machine, more under load); the report must come well before that.
TEST_F(Cli, RegressChecksEveryCaseBeforeSimulatingAny) {
  Write("slow.json", R"({"simulation": {"duration": 1, "output_step": 0.01, "integrator": "rk4", "step": 1e-7},
    "scenarios": [{"name": "step", "reference": {"type": "step"}}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [20, 20], "k2": [400, 400]}]})");
  Write("bad.json", Edited(kBaseStudy, BadStudies()[3]));  // 1e999
  const std::string slow_case =
      R"({"spec": "slow.json", "expect": [{"scenario": "step", "controller": "bs", "metric": "iae", "joint": 1, "value": 1}]})";
  const struct {
    std::string name, second_case, file, pointer;
  } cases[] = {
      {"bad spec", R"({"spec": "bad.json", "expect": []})", "bad.json", "/simulation/duration"},
      {"unknown scenario",
       R"({"spec": "slow.json", "expect": [{"scenario": "nope", "controller": "bs", "metric": "iae", "joint": 1, "value": 1}]})",
       "reg.json", "/cases/1/expect/0/scenario"},
      {"unknown metric",
       R"({"spec": "slow.json", "expect": [{"scenario": "step", "controller": "bs", "metric": "iea", "joint": 1, "value": 1}]})",
       "reg.json", "/cases/1/expect/0/metric"},
      {"missing spec", R"({"spec": "gone.json", "expect": []})", "reg.json", "/cases/1/spec"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    Write("reg.json", R"({"cases": [)" + slow_case + ", " + c.second_case + "]}");
    const auto start = std::chrono::steady_clock::now();
    const CliResult r = Run("regress reg.json");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err.find("error: " + c.file + ": " + c.pointer + ": "), 0u) << r.err;
    EXPECT_LT(seconds, 5.0) << "the first case was simulated before the second was checked";
  }
}

// `compare` checks that the studies share a scenario before simulating them.
TEST_F(Cli, CompareChecksForASharedScenarioBeforeSimulating) {
  Write("slow.json", R"({"simulation": {"duration": 1, "output_step": 0.01, "integrator": "rk4", "step": 1e-7},
    "scenarios": [{"name": "step", "reference": {"type": "step"}}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [20, 20], "k2": [400, 400]}]})");
  json other = json::parse(kBaseStudy);
  other["scenarios"][0]["name"] = "other";
  Write("other.json", other.dump(2));
  WriteExistingResults(dir_);
  const std::map<std::string, std::string> before = Snapshot(dir_);
  const auto start = std::chrono::steady_clock::now();
  const CliResult r = Run("compare slow.json other.json --out existing");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err, "error: other.json: /scenarios: shares no scenario name with slow.json: expected one of "
                   "[\"step\"], got [\"other\"]\n");
  EXPECT_LT(seconds, 5.0) << "the studies were simulated before the check";
  EXPECT_EQ(Snapshot(dir_), before);
}

// Options of `regress --record` that take numbers reject what is not one.
TEST_F(Cli, RegressRecordRejectsNonFiniteTolerances) {
  Write("good.json", kBaseStudy);
  for (const char* value : {"inf", "nan", "-1", "''", "1e999", "0.1x"}) {
    SCOPED_TRACE(value);
    const CliResult r = Run(std::string("regress --record good.json --out r.json --rtol ") + value);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--rtol needs a finite non-negative number"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ + "/r.json"));
  }
}

// The error report stays on one line whatever the offending key contains.
TEST_F(Cli, ErrorReportIsOneLineForAKeyWithANewline) {
  json doc = json::parse(kGoodStudy);
  doc["bad\nkey"] = 1;  // written escaped in the file, a newline once parsed
  const std::string spec = Write("newline_key.json", doc.dump());
  ExpectOneErrorLine(Run("validate " + Quote(spec)), spec, "/bad");
}

// Every run gets its own CSV: names that join to the same
// <scenario>__<controller>.csv must be rejected or kept apart.
TEST_F(Cli, DistinctRunsNeverShareACsvFile) {
  json doc = json::parse(kGoodStudy);
  doc["scenarios"] = json::array(
      {{{"name", "a__b"}, {"reference", {{"type", "step"}}}}, {{"name", "a"}, {"reference", {{"type", "step"}}}}});
  doc["controllers"] =
      json::array({{{"type", "backstepping"}, {"name", "c"}, {"k1", {20, 20}}, {"k2", {400, 400}}},
                   {{"type", "backstepping"}, {"name", "b__c"}, {"k1", {20, 20}}, {"k2", {400, 400}}}});
  const std::string spec = Write("collide.json", doc.dump(2));
  const CliResult v = Run("validate " + Quote(spec));
  if (v.code == 2) {  // rejected up front: fine, with the usual one-line report
    ExpectOneErrorLine(v, spec, "/name");
    return;
  }
  ASSERT_EQ(v.code, 0) << v.err;
  const std::string out = dir_ + "/out";
  ASSERT_EQ(Run("simulate " + Quote(spec) + " --out " + Quote(out)).code, 0);
  const json summary = json::parse(ReadText(out + "/summary.json"));
  ASSERT_EQ(summary["runs"].size(), 4u);
  std::set<std::string> csvs;
  for (const json& run : summary["runs"]) {
    const std::string csv = run.value("csv", "");
    EXPECT_TRUE(csvs.insert(csv).second) << "two runs write " << csv;
    EXPECT_TRUE(fs::exists(out + "/" + csv)) << csv;
  }
}

// With a log block, simulate writes one identification log per run beside
// summary.json, names it there, and no log shares a name with a run CSV.
TEST_F(Cli, SimulateWritesTheIdentificationLogOfEveryRun) {
  json doc = json::parse(kGoodStudy);
  doc["log"] = {{"rate", 200}};
  const std::string spec = Write("logged.json", doc.dump(2));
  const std::string out = dir_ + "/out";
  const CliResult r = Run("simulate " + Quote(spec) + " --out " + Quote(out));
  ASSERT_EQ(r.code, 0) << r.err;
  const json summary = json::parse(ReadText(out + "/summary.json"));
  std::set<std::string> files;
  for (const json& run : summary["runs"]) {
    const std::string log = run.value("log", "");
    EXPECT_EQ(log, "log__" + run["scenario"].get<std::string>() + "__" + run["controller"].get<std::string>() + ".csv");
    EXPECT_TRUE(files.insert(log).second && files.insert(run["csv"].get<std::string>()).second) << log;
    const std::string text = ReadText(out + "/" + log);
    EXPECT_EQ(text.substr(0, text.find('\n')), "t,q1,q2,tau1,tau2,dq1,dq2") << log;
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 43) << log;  // header, t = 0, 5 ms, ..., 0.205 s
  }
  EXPECT_FALSE(summary["runs"].empty());
}

// regress --record creates the folder of its output like every --out, and
// records the command as it was run; the file then passes.
TEST_F(Cli, RegressRecordCreatesItsFolderAndRecordsTheCommand) {
  Write("good.json", kGoodStudy);
  const CliResult r = Run("regress --record good.json --out new/deeper/r.json --rtol 1e-5");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir_ + "/new/deeper/r.json"));
  const json rec = json::parse(ReadText(dir_ + "/new/deeper/r.json"));
  EXPECT_EQ(rec["command"], std::string(SCARATUNE_CLI) + " regress --record good.json --out new/deeper/r.json --rtol 1e-5");
  EXPECT_EQ(rec["cases"][0]["spec"], "../../good.json");
  const CliResult check = Run("regress new/deeper/r.json");
  EXPECT_EQ(check.code, 0) << check.out << check.err;
}

// --version, resolve (every default filled in, so tuning pointers can be
// read off it) and validate's summary.
TEST_F(Cli, VersionResolveAndValidateSummary) {
  const CliResult v = Run("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("scaratune ", 0), 0u) << v.out;
  EXPECT_NE(v.out.find("(git "), std::string::npos) << v.out;
  Write("good.json", kGoodStudy);
  const CliResult r = Run("resolve good.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json doc = json::parse(r.out);
  EXPECT_EQ(doc.at(json::json_pointer("/controllers/0/backstepping/k1/0")), 1000.0);  // the paper's k1 (model-and-laws.md)
  EXPECT_EQ(doc.at(json::json_pointer("/controllers/0/T_C")), 0.3);
  EXPECT_EQ(doc.at(json::json_pointer("/simulation/rtol")), 1e-6);
  const CliResult val = Run("validate good.json");
  ASSERT_EQ(val.code, 0) << val.err;
  EXPECT_NE(val.out.find("  scenario step: step to [1, 0.5] rad, 1 disturbance(s)"), std::string::npos) << val.out;
  EXPECT_NE(val.out.find("  controller bs_soft: backstepping"), std::string::npos) << val.out;
  // The uncertainty block: plan, and each parameter's distribution and nominal value.
  json uncertain = json::parse(kGoodStudy);
  uncertain["uncertainty"] = {
      {"samples", 40}, {"sampling", "random"}, {"seed", 9},
      {"parameters", json::array({{{"path", "/plant/inertia_scale"}, {"distribution", "uniform"}, {"min", 0.8}, {"max", 1.2}},
                                  {{"path", "/plant/viscous_friction/0"}, {"distribution", "normal"}, {"mean", 0.01},
                                   {"std", 0.002}, {"lower", 0.0}}})}};
  Write("uncertain.json", uncertain.dump());
  const CliResult u = Run("validate uncertain.json");
  ASSERT_EQ(u.code, 0) << u.err;
  EXPECT_NE(u.out.find("  uncertainty: 2 parameters, 40 samples, random, seed 9\n"), std::string::npos) << u.out;
  EXPECT_NE(u.out.find("    parameter /plant/inertia_scale uniform [0.8, 1.2]; nominal 1\n"), std::string::npos) << u.out;
  EXPECT_NE(u.out.find("    parameter /plant/viscous_friction/0 normal mean 0.01, std 0.002, truncated to [0, inf]; nominal "),
            std::string::npos) << u.out;
}

// A saturated, chattering run: the applied-torque figures and a warning; with
// SCARATUNE_FIGURES=off the same files but no figure.
TEST_F(Cli, SimulateWarnsOfSaturationAndDrawsTheTorque) {
  Write("sat.json", R"({"name": "sat", "simulation": {"duration": 0.05, "output_step": 0.001},
    "scenarios": [{"name": "step", "reference": {"type": "step"}, "torque_limit": 1}],
    "controllers": [{"type": "backstepping"}]})");
  {
    const scaratune_test::ScopedEnvironment off("SCARATUNE_FIGURES", "off");
    const CliResult r = Run("simulate sat.json --out off");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir_ + "/off/summary.json"));
    EXPECT_TRUE(fs::exists(dir_ + "/off/step__backstepping.csv"));
    for (const auto& entry : fs::directory_iterator(dir_ + "/off")) {
      EXPECT_NE(entry.path().extension(), ".png") << entry.path();
    }
    EXPECT_EQ(r.err.find("gnuplot"), std::string::npos) << r.err;
  }
  const scaratune_test::ScopedEnvironment on("SCARATUNE_FIGURES", "on");
  const CliResult r = Run("simulate sat.json --out out");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: step x backstepping, joint 1: torque at its limit "), std::string::npos) << r.err;
  const json summary = json::parse(ReadText(dir_ + "/out/summary.json"));
  const json& j1 = summary["runs"][0]["metrics"]["joints"][0];
  EXPECT_GT(j1["saturation_fraction"].get<double>(), 0.5);
  EXPECT_TRUE(j1["torque_reversals"].is_number());
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    for (const char* f : {"step_q1.png", "step_q2.png", "step_tau1.png", "step_tau2.png"}) {
      EXPECT_TRUE(fs::exists(dir_ + "/out/" + f)) << f;
    }
  }
}

TEST_F(Cli, MissingSpecFileExitsTwo) {
  const std::string spec = dir_ + "/nowhere.json";
  const std::string out = dir_ + "/out";
  ExpectOneErrorLine(Run("simulate " + Quote(spec) + " --out " + Quote(out)), spec, "");
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(Cli, UsageErrorsExitTwo) {
  const std::string spec = Write("good.json", kGoodStudy);
  const std::string out = dir_ + "/out";
  EXPECT_EQ(Run("").code, 2);
  EXPECT_EQ(Run("frobnicate " + Quote(spec)).code, 2);
  EXPECT_EQ(Run("validate").code, 2);
  EXPECT_EQ(Run("validate " + Quote(spec) + " " + Quote(spec)).code, 2);
  const CliResult no_out = Run("simulate " + Quote(spec));
  EXPECT_EQ(no_out.code, 2);
  EXPECT_NE(no_out.err.find("--out"), std::string::npos) << no_out.err;
  EXPECT_EQ(Run("simulate " + Quote(spec) + " --out").code, 2);
  EXPECT_EQ(Run("simulate " + Quote(spec) + " --bogus " + Quote(out)).code, 2);
  EXPECT_EQ(Run("simulate --out " + Quote(out)).code, 2);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(Run("--help").code, 0);
}

TEST_F(Cli, SimulateWritesSummaryAndOneCsvPerRun) {
  const std::string spec = Write("good.json", kGoodStudy);
  const std::string out = dir_ + "/results/nested";  // parents are created
  const CliResult r = Run("simulate " + Quote(spec) + " --out " + Quote(out));
  ASSERT_EQ(r.code, 0) << r.err;

  // No temporary files remain.
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_NE(e.path().filename().string()[0], '.') << "leftover " << e.path();
  }

  const json summary = json::parse(ReadText(out + "/summary.json"));  // throws on NaN or truncation
  EXPECT_EQ(summary.at("name"), "cli_study");
  ASSERT_TRUE(summary.at("runs").is_array());
  ASSERT_EQ(summary["runs"].size(), 4u);  // 2 scenarios × 2 controllers
  const json study = json::parse(kGoodStudy);
  std::set<std::pair<std::string, std::string>> pairs;
  for (const json& run : summary["runs"]) {
    const std::string scenario = run.at("scenario"), controller = run.at("controller");
    SCOPED_TRACE(scenario + " x " + controller);
    pairs.insert({scenario, controller});
    ASSERT_EQ(run.at("status"), "ok");
    const json& metrics = run.at("metrics");
    ASSERT_TRUE(metrics.at("joints").is_array());
    ASSERT_EQ(metrics["joints"].size(), 2u);
    ASSERT_TRUE(metrics.at("control_energy").is_number());
    EXPECT_GT(metrics["control_energy"].get<double>(), 0.0);
    for (const json& jm : metrics["joints"]) {
      // Defined for every ok run: no null (the JSON form of NaN/inf) allowed.
      for (const char* key : {"steady_state_error", "max_abs_error", "iae", "ise", "itae", "peak_torque"}) {
        ASSERT_TRUE(jm.contains(key)) << key;
        EXPECT_TRUE(jm[key].is_number()) << key << " = " << jm[key];
        EXPECT_GE(jm[key].get<double>(), 0.0) << key;
      }
      for (const char* key : {"rise_time", "settling_time", "overshoot"}) ASSERT_TRUE(jm.contains(key)) << key;
      const bool disturbed = scenario == "step";
      for (const char* key : {"peak_deviation", "recovery_time", "iae_after"}) {
        EXPECT_EQ(jm.contains(key), disturbed) << key;
      }
      if (scenario == "track") {  // not a step: step metrics are null
        EXPECT_TRUE(jm["rise_time"].is_null());
        EXPECT_TRUE(jm["overshoot"].is_null());
      }
    }
    const json& solver = run.at("solver");
    for (const char* key : {"accepted_steps", "rejected_steps", "rhs_evaluations"}) {
      ASSERT_TRUE(solver.contains(key)) << key;
      EXPECT_TRUE(solver[key].is_number_integer()) << key;
    }
    EXPECT_GT(solver["accepted_steps"].get<long>(), 0);
    EXPECT_GT(solver["rhs_evaluations"].get<long>(), solver["accepted_steps"].get<long>());

    // The CSV of this run.
    const std::string csv_name = scenario + "__" + controller + ".csv";
    EXPECT_EQ(run.value("csv", ""), csv_name);
    const std::string csv_path = out + "/" + csv_name;
    ASSERT_TRUE(fs::exists(csv_path)) << csv_path;
    const std::vector<std::string> lines = Lines(ReadText(csv_path));
    ASSERT_GE(lines.size(), 3u);
    EXPECT_EQ(lines[0], "t,q1,q2,dq1,dq2,q1d,q2d,tau1,tau2");
    std::vector<std::vector<double>> rows;
    for (std::size_t i = 1; i < lines.size(); ++i) {
      const std::vector<std::string> fields = Split(lines[i], ',');
      ASSERT_EQ(fields.size(), 9u) << "row " << i << ": " << lines[i];
      std::vector<double> row;
      for (const std::string& f : fields) {
        std::size_t used = 0;
        const double v = std::stod(f, &used);
        ASSERT_EQ(used, f.size()) << "row " << i << ": " << lines[i];
        ASSERT_TRUE(std::isfinite(v)) << "row " << i << ": " << lines[i];
        row.push_back(v);
      }
      rows.push_back(row);
    }
    // Grid 0, 0.01, ..., 0.20, then the horizon 0.205 itself.
    ASSERT_EQ(rows.size(), 22u);
    for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
      EXPECT_NEAR(rows[i][0], 0.01 * static_cast<double>(i), 1e-12) << "row " << i + 1;  // %.10g printing
    }
    EXPECT_NEAR(rows.back()[0], 0.205, 1e-12);  // the last row is at the duration (%.10g printing)
    // The first row is the initial state, the reference columns are qd(t).
    const json& sc = study["scenarios"][scenario == "step" ? 0 : 1];
    const std::vector<double> x0 = sc.value("initial_state", std::vector<double>{0, 0, 0, 0});
    for (int k = 0; k < 4; ++k) EXPECT_EQ(rows[0][1 + k], x0[k]) << "initial state column " << k + 1;
    for (const std::vector<double>& row : rows) {
      const double t = row[0];
      const double q1d = scenario == "step" ? 1.0 : 1.0 - std::cos(M_PI * t);
      const double q2d = scenario == "step" ? 0.5 : 0.5 - 0.5 * std::cos(M_PI * t);
      EXPECT_NEAR(row[5], q1d, 1e-9 * std::max(1.0, q1d)) << "t = " << t;  // 10 significant digits printed
      EXPECT_NEAR(row[6], q2d, 1e-9 * std::max(1.0, q2d)) << "t = " << t;  // 10 significant digits printed
    }
    // Two outputs of one run agree: |q(T) − qd(T)| in the CSV is the steady-state error.
    for (int j = 0; j < 2; ++j) {
      const double e_csv = std::abs(rows.back()[1 + j] - rows.back()[5 + j]);
      const double sse = metrics["joints"][j]["steady_state_error"].get<double>();
      EXPECT_NEAR(e_csv, sse, 2e-10) << "joint " << j + 1;  // two values printed to 10 digits, |q| ≤ 1
    }
  }
  EXPECT_EQ(pairs.size(), 4u);
  EXPECT_TRUE(summary.contains("provenance"));
}

// When the horizon is on the output grid, its row appears once, as the last.
TEST_F(Cli, CsvEndsOnceAtAHorizonOnTheGrid) {
  const std::string spec = Write("grid.json", R"({
    "simulation": {"duration": 0.3, "output_step": 0.1},
    "scenarios": [{"name": "s", "reference": {"type": "step"}}],
    "controllers": [{"type": "backstepping", "k1": [20, 20], "k2": [400, 400]}]})");
  const std::string out = dir_ + "/out";
  ASSERT_EQ(Run("simulate " + Quote(spec) + " --out " + Quote(out)).code, 0);
  const std::vector<std::string> lines = Lines(ReadText(out + "/s__backstepping.csv"));
  ASSERT_EQ(lines.size(), 5u);  // header + t = 0, 0.1, 0.2, 0.3
  const double expected[4] = {0.0, 0.1, 0.2, 0.3};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(std::stod(Split(lines[1 + i], ',')[0]), expected[i], 1e-12) << lines[1 + i];  // %.10g printing
  }
}


// A run that fails is a status in summary.json, not an error of the program:
// backstepping with a 10 ms zero-order hold and k2·T_s = 100 blows up (the
// held command overshoots; tuner_test's DivergingSimulation case).
TEST_F(Cli, FailedRunIsAStatusWithNullMetricsAndExitZero) {
  const std::string spec = Write("fails.json", R"({
    "name": "fails",
    "simulation": {"duration": 1.0, "output_step": 0.01, "max_steps": 20000},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [0, 1]}, "sample_time": 0.01}],
    "controllers": [{"name": "bad", "type": "backstepping", "k1": [5, 5], "k2": [10, 10000]},
                    {"name": "good", "type": "backstepping", "k1": [5, 5], "k2": [10, 50]}]})");
  const CliResult r = Run("simulate " + Quote(spec) + " --out out");
  ASSERT_EQ(r.code, 0) << r.err;
  const json summary = json::parse(ReadText(dir_ + "/out/summary.json"));
  ASSERT_EQ(summary["runs"].size(), 2u);
  const json& bad = summary["runs"][0];
  ASSERT_EQ(bad["controller"], "bad");
  const std::set<std::string> failures{"non_finite_state", "bound_exceeded", "step_size_underflow", "max_steps"};
  EXPECT_EQ(failures.count(bad["status"].get<std::string>()), 1u) << bad["status"];
  EXPECT_TRUE(bad["metrics"].is_null());
  ASSERT_TRUE(bad.contains("failure"));
  EXPECT_GT(bad["failure"]["time"].get<double>(), 0.0);
  EXPECT_LT(bad["failure"]["time"].get<double>(), 1.0);
  EXPECT_FALSE(bad["failure"]["reason"].get<std::string>().empty());
  EXPECT_EQ(bad["solver"]["t_end"], bad["failure"]["time"]);
  const json& good = summary["runs"][1];
  EXPECT_EQ(good["status"], "ok");
  EXPECT_TRUE(good["metrics"].is_object());
  EXPECT_FALSE(good.contains("failure"));
}

// Exit status 1: an output file that cannot be written (its folder's parent is
// a regular file), after a message naming the path; not 0 and not 2.
TEST_F(Cli, UnwritableOutputExitsOne) {
  const std::string spec = Write("good.json", kGoodStudy);
  Write("blocker", "a file, not a folder\n");
  const CliResult r = Run("simulate " + Quote(spec) + " --out blocker/out");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("blocker"), std::string::npos) << r.err;
}

// The CSV's tau columns are the applied torque: after saturation (|tau_j| ≤
// torque_limit_j; joint 1's 0.5 N·m is reached at the start of the step, about
// M11·k1·k2 = 7 N·m demanded; joint 2's 100 N·m never) and the zero-order hold
// (constant within each sample interval), without the disturbance torque
// (which would push |tau_1| to 0.7 N·m, past the limit).
TEST_F(Cli, CsvTorqueIsSaturatedHeldAndWithoutDisturbance) {
  const std::string spec = Write("tau.json", R"({
    "name": "tau",
    "simulation": {"duration": 0.1, "output_step": 0.001},
    "scenarios": [{"name": "s", "reference": {"type": "step", "target": [1, 1]},
                   "torque_limit": [0.5, 100], "sample_time": 0.01,
                   "disturbances": [{"joint": 1, "start": 0.0, "torque": 0.2},
                                    {"joint": 2, "start": 0.0, "torque": -0.2}]}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [5, 5], "k2": [20, 20]}]})");
  const CliResult r = Run("simulate " + Quote(spec) + " --out out");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = Lines(ReadText(dir_ + "/out/s__bs.csv"));
  ASSERT_EQ(lines[0], "t,q1,q2,dq1,dq2,q1d,q2d,tau1,tau2");
  ASSERT_EQ(lines.size(), 102u);  // t = 0, 0.001, ..., 0.1
  const double limit[2] = {0.5, 100.0};
  std::vector<std::vector<double>> rows;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::vector<double> row;
    for (const std::string& f : Split(lines[i], ',')) row.push_back(std::stod(f));
    rows.push_back(row);
  }
  EXPECT_EQ(std::abs(rows[0][7]), limit[0]) << "joint 1 saturated at t = 0";
  for (int j = 0; j < 2; ++j) {
    for (const auto& row : rows) EXPECT_LE(std::abs(row[7 + j]), limit[j]) << "t = " << row[0];
  }
  // Rows 10k+1 ... 10k+9 lie inside the sample interval [0.01k, 0.01(k+1)): the held value of row 10k.
  int changes = 0;
  for (std::size_t k = 0; k < 10; ++k) {
    for (std::size_t i = 10 * k + 1; i < 10 * k + 10; ++i) {
      for (int j = 0; j < 2; ++j) EXPECT_EQ(rows[i][7 + j], rows[10 * k][7 + j]) << "t = " << rows[i][0];
    }
    if (k > 0) changes += rows[10 * k][7] != rows[10 * k - 10][7] || rows[10 * k][8] != rows[10 * k - 10][8];
  }
  EXPECT_GT(changes, 0);  // the held command is updated at the sample instants
}

}  // namespace cli_test
