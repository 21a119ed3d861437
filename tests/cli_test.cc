// The scaratune command line (src/cli/main.cc), run as a separate process:
// exit codes, error lines, and the files `simulate` writes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> Split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, sep)) out.push_back(field);
  if (!line.empty() && line.back() == sep) out.push_back("");
  return out;
}

struct CliResult {
  int code = -1;
  std::string out, err;
};

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = ::testing::TempDir() + "scaratune_cli_XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    ASSERT_NE(::mkdtemp(buf.data()), nullptr);
    dir_ = buf.data();
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Runs the CLI with `args` (already quoted as needed) from the temporary folder.
  CliResult Run(const std::string& args) {
    const std::string out = dir_ + "/.stdout", err = dir_ + "/.stderr";
    const std::string cmd =
        "cd " + Quote(dir_) + " && " + Quote(SCARATUNE_CLI) + " " + args + " >" + Quote(out) + " 2>" + Quote(err);
    const int status = std::system(cmd.c_str());
    CliResult r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = ReadText(out);
    r.err = ReadText(err);
    fs::remove(out);
    fs::remove(err);
    return r;
  }

  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }

  std::string dir_;
};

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

TEST_F(Cli, BadInputExitsTwoWithOneLineAndWritesNothing) {
  json wrong_type = json::parse(kGoodStudy);
  wrong_type["simulation"]["max_steps"] = "100";
  json unknown_key = json::parse(kGoodStudy);
  unknown_key["scenarios"][1]["reference"]["phase"] = 0.5;
  json bad_md = json::parse(kGoodStudy);
  bad_md["controllers"][0]["pch"] = {{"a", {1, 2, 1}}};
  const struct {
    std::string name, text, pointer;
  } cases[] = {
      {"wrong_type.json", wrong_type.dump(2), "/simulation/max_steps"},
      {"unknown_key.json", unknown_key.dump(2), "/scenarios/1/reference/phase"},
      {"bad_md.json", bad_md.dump(2), "/controllers/0/pch/a"},
      // Malformed JSON has no pointer; the line names the position instead.
      {"malformed.json", "{\n  \"name\": \"x\",\n  \"scenarios\": [\n}\n", "line 4"},
      {"overflow.json", "{\"simulation\": {\"duration\": 1e999}}", "1e999"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string spec = Write(c.name, c.text);
    ExpectOneErrorLine(Run("validate " + Quote(spec)), spec, c.pointer);
    const std::string out = dir_ + "/out_" + c.name;
    ExpectOneErrorLine(Run("simulate " + Quote(spec) + " --out " + Quote(out)), spec, c.pointer);
    EXPECT_FALSE(fs::exists(out)) << "the output folder was created for a rejected study";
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

}  // namespace
