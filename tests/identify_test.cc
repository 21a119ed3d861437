// Tests of `scaratune identify` (issue 29 items 1-3): the identification
// block, the log reader and the inverse-dynamics fit end to end.
//  - On a log written here from the known paper SCARA (paper_scara.urdf:
//    RNEA, not the regressor, plus viscous and Coulomb friction plus Gaussian
//    torque noise of known σ), every base parameter is within 3 standard
//    errors of the truth: the paper's printed coefficients 0.065, 0.003006,
//    0.002535, 0.02934 through the URDF's combinations, and the friction;
//    with q̇ logged (columns by joint name, in another order) and derived.
//    The same log with tau1 and tau2 swapped in the header fails the check.
//  - Every bad log is refused naming the file and the line; the CLI exits 2
//    and writes nothing.
#include "scaratune/identification/identify.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "identification_test_util.h"
#include "scaratune/model/regressor.h"
#include "scaratune/model/urdf.h"
#include "scaratune/study/identification_data.h"
#include "test_util.h"

namespace scaratune {
namespace identify_test {

using identification_test::Random;
using identification_test::RobotPath;
using identification_test::TrueTorque;

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);
const double kFv[2] = {0.01, 0.005}, kFc[2] = {0.02, 0.01};  // the plant's friction (N·m·s/rad, N·m)
const double kSigma[2] = {0.004, 0.002};                     // torque noise, N·m

Chain ScaraWithFriction() {
  Chain chain = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  for (int j = 0; j < 2; ++j) {
    chain.joints[static_cast<std::size_t>(j)].damping = kFv[j];
    chain.joints[static_cast<std::size_t>(j)].friction = kFc[j];
  }
  return chain;
}

std::string Number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// 3 s at 1 kHz of three sines per joint (0.3 to 1.9 Hz): the header as given
// (`columns` among t, q1, q2, dq1, dq2, tau1, tau2 in their order, each
// written under the name `header` gives it), the values from the true robot.
std::string ScaraLog(const std::vector<std::string>& columns, const std::vector<std::string>& header, unsigned seed,
                     int samples = 3000, double noise_scale = 1.0) {
  const Chain chain = ScaraWithFriction();
  const double f[2][3] = {{0.3, 0.9, 1.9}, {0.45, 1.1, 1.7}}, a[2] = {1.2, 1.5};
  Random noise(seed);
  std::string text;
  for (std::size_t c = 0; c < header.size(); ++c) text += (c ? "," : "") + header[c];
  text += "\n";
  for (int k = 0; k < samples; ++k) {
    const double t = k * 1e-3;
    Eigen::VectorXd q = Eigen::VectorXd::Zero(2), dq = q, ddq = q;
    for (int j = 0; j < 2; ++j) {
      for (int h = 0; h < 3; ++h) {
        const double w = 2 * M_PI * f[j][h], phase = w * t + 1.3 * h + 0.7 * j;
        q(j) += a[j] / (h + 1) * std::sin(phase);
        dq(j) += a[j] / (h + 1) * w * std::cos(phase);
        ddq(j) -= a[j] / (h + 1) * w * w * std::sin(phase);
      }
    }
    const Eigen::VectorXd tau = TrueTorque(chain, kGravity, q, dq, ddq, RegressorOptions{}.coulomb_velocity);
    const double noisy[2] = {tau(0) + noise_scale * kSigma[0] * noise.Normal(),
                             tau(1) + noise_scale * kSigma[1] * noise.Normal()};
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const std::string& name = columns[c];
      const int j = name.back() - '1';
      const double v = name == "t"                   ? t
                       : name.compare(0, 2, "dq") == 0 ? dq(j)
                       : name[0] == 'q'              ? q(j)
                                                     : noisy[j];
      text += (c ? "," : "") + Number(v);
    }
    text += "\n";
  }
  return text;
}

// A study whose identification block reads `data` (beside it) with the paper SCARA's URDF.
std::string StudyText(const std::string& data, const std::string& extra = "") {
  return R"({"name": "identify_test", "scenarios": [{"name": "s", "reference": {"type": "step"}}],
    "controllers": [{"type": "backstepping"}],
    "identification": {"data": ")" + data + R"(", "robot": ")" + RobotPath("paper_scara.urdf") + "\"" + extra + "}}";
}

// (β̂ − β) / se of every base parameter, β from the printed coefficients and the friction.
std::vector<std::pair<std::string, double>> ZScores(const IdentificationResult& r) {
  const double l1 = 0.2;  // the URDF's first link (joint2's origin)
  const std::map<std::string, double> truth = {
      {"link1.Izz + 0.04·link2.m", 0.065 - 0.02934},  // I1 + m1 lc1² + m2 l1² = 0.065 − (I2 + m2|c2|²)
      {"link2.Izz", 0.02934},
      {"link2.mx", 0.003006 / l1},
      {"link2.my", 0.002535 / l1},
      {"joint1.Fv", kFv[0]},
      {"joint2.Fv", kFv[1]},
      {"joint1.Fc", kFc[0]},
      {"joint2.Fc", kFc[1]}};
  std::vector<std::pair<std::string, double>> z;
  for (int k = 0; k < r.base.rank(); ++k) {
    const std::string& name = r.base.names[static_cast<std::size_t>(k)];
    const auto it = truth.find(name);
    z.emplace_back(name, it == truth.end() ? HUGE_VAL : (r.fit.estimate(k) - it->second) / r.fit.standard_error(k));
  }
  return z;
}

double MaxAbs(const std::vector<std::pair<std::string, double>>& z, std::string* report) {
  double worst = 0.0;
  for (const auto& [name, v] : z) {
    worst = std::max(worst, std::abs(v));
    *report += name + " " + Number(v) + "; ";
  }
  return worst;
}

class Identify : public scaratune_test::CliTest {
 protected:
  IdentificationResult Fit(const std::string& csv, const std::string& extra) {
    Write("log.csv", csv);
    return IdentifyStudy(LoadStudy(Write("study.json", StudyText("log.csv", extra))));
  }
};

TEST_F(Identify, ThePaperScaraWithinThreeStandardErrorsOfThePrintedCoefficients) {
  const std::string sigma = R"(, "noise": [0.004, 0.002], "filter": {"cutoff_hz": 20})";
  // q̇ logged; columns by joint name, in another order.
  const IdentificationResult logged =
      Fit(ScaraLog({"tau2", "q1", "t", "dq2", "q2", "dq1", "tau1"},
                   {"tau_joint2", "q_joint1", "t", "dq_joint2", "q2", "dq1", "tau1"}, 5),
          sigma);
  ASSERT_EQ(logged.base.rank(), 8);
  std::string report;
  EXPECT_LT(MaxAbs(ZScores(logged), &report), 3.0) << report;
  EXPECT_TRUE(logged.dq_logged);
  EXPECT_EQ(logged.samples_logged, 3000);
  EXPECT_EQ(logged.edge_samples, 300);  // ceil(3 · 4 · 1000 / (2 · 20))
  EXPECT_EQ(logged.samples_used, 2400);
  EXPECT_NEAR(logged.fit.residual_rms(0), kSigma[0], 0.1 * kSigma[0]);
  // 17 requested parameters are not identifiable alone: link1.Izz and link2.m enter only through
  // their combination, the other 15 not at all (SCARA axes are vertical).
  EXPECT_EQ(logged.fit.warnings.size(), 17u);
  // q̇ derived from q.
  const IdentificationResult derived = Fit(ScaraLog({"t", "q1", "q2", "tau1", "tau2"}, {"t", "q1", "q2", "tau1", "tau2"}, 6), sigma);
  report.clear();
  EXPECT_LT(MaxAbs(ZScores(derived), &report), 3.0) << report;
  EXPECT_FALSE(derived.dq_logged);
  // The check can fail: the same log with the torque columns' names swapped.
  const IdentificationResult swapped =
      Fit(ScaraLog({"t", "q1", "q2", "tau1", "tau2"}, {"t", "q1", "q2", "tau2", "tau1"}, 6), sigma);
  report.clear();
  EXPECT_GT(MaxAbs(ZScores(swapped), &report), 3.0) << report;
}

// The issue's coverage check through identify's own steps (filter, edges,
// base parameters, WLS): 100 noise seeds on one trajectory (the log built in
// memory, not as CSV), the 95 % intervals (±1.96 se) cover the truth in
// 90–99 % of the 800 (seed, parameter) cases and for each parameter in at
// least 86 of its 100 (least_squares_test.cc says why these bounds).
TEST_F(Identify, NinetyFivePercentIntervalsCoverTheTruthOverAHundredSeeds) {
  Write("log.csv", "t,q1,q2,tau1,tau2\n");
  const Study study = LoadStudy(Write("study.json", StudyText("log.csv", R"(, "noise": [0.004, 0.002], "filter": {"cutoff_hz": 20})")));
  const Chain robot = ReadUrdfChain(RobotPath("paper_scara.urdf"));
  // The noise-free log, parsed once; each seed adds its noise to τ.
  const IdentificationData clean =
      ParseIdentificationData(ScaraLog({"t", "q1", "q2", "tau1", "tau2"}, {"t", "q1", "q2", "tau1", "tau2"}, 1, 2000, 0.0), robot,
                              "clean.csv");
  std::vector<int> covered(8, 0);
  int beyond3 = 0;
  for (unsigned seed = 1; seed <= 100; ++seed) {
    IdentificationData data = clean;
    Random noise(500 + seed);
    for (int k = 0; k < data.samples(); ++k) {
      for (int j = 0; j < 2; ++j) data.tau(k, j) += kSigma[j] * noise.Normal();
    }
    const std::vector<std::pair<std::string, double>> z = ZScores(scaratune::Identify(study, robot, data));
    ASSERT_EQ(z.size(), 8u);
    for (std::size_t k = 0; k < 8; ++k) {
      covered[k] += std::abs(z[k].second) <= 1.959963984540054;
      beyond3 += std::abs(z[k].second) > 3.0;
    }
  }
  int pooled = 0;
  std::string report;
  for (std::size_t k = 0; k < 8; ++k) {
    pooled += covered[k];
    report += std::to_string(covered[k]) + " ";
    EXPECT_GE(covered[k], 86) << "parameter " << k << ": " << report;
  }
  std::printf("coverage per base parameter (of 100): %s; pooled %d of 800; beyond 3 se: %d\n", report.c_str(), pooled,
              beyond3);
  EXPECT_GE(pooled, 720);
  EXPECT_LE(pooled, 792);
}

// Bad logs: each a LogError naming the file and the line (checked through
// the library, a CLI process costs 0.1 s); through the CLI one bad log and one
// bad block: exit 2 with one line, nothing written.
TEST_F(Identify, EveryBadLogNamesFileAndLineAndTheCliWritesNothing) {
  const std::string good = ScaraLog({"t", "q1", "q2", "tau1", "tau2"}, {"t", "q1", "q2", "tau1", "tau2"}, 7, 1500);
  const auto replace_line = [&](int line, const std::string& text) {
    std::vector<std::string> lines = scaratune_test::Lines(good);
    lines[static_cast<std::size_t>(line - 1)] = text;
    std::string out;
    for (const std::string& l : lines) out += l + "\n";
    return out;
  };
  struct Case {
    std::string name, csv, expected;
  };
  const std::vector<Case> cases = {
      {"time", replace_line(41, "0.038,0.1,0.2,0.3,0.4"), "bad_time.csv:41: t = 0.038 does not increase"},
      {"nan", replace_line(17, "0.015,0.1,nan,0.3,0.4"), "bad_nan.csv:17: q2 is nan, not a finite number"},
      {"missing", "t,q1,q2,tau1\n0,0,0,0\n", "bad_missing.csv:1: missing column \"tau2\" (or \"tau_joint2\")"},
      {"joints", "t,q1,q2,q3,tau1,tau2,tau3\n0,0,0,0,0,0,0\n", "bad_joints.csv:1: the log has q1..q3: 3 joints"},
      {"fields", replace_line(9, "0.007,0.1,0.2"), "bad_fields.csv:9: 3 fields, the header has 5"},
      {"uniform", replace_line(101, "0.0995,0.1,0.2,0.3,0.4"), "bad_uniform.csv:101: the sampling interval"},
      {"few", ScaraLog({"t", "q1", "q2", "tau1", "tau2"}, {"t", "q1", "q2", "tau1", "tau2"}, 7, 600),
       "bad_few.csv:601: 600 samples, of which 0 remain after the filter's start-up"},
  };
  for (const Case& c : cases) {
    const std::string csv = "bad_" + c.name + ".csv";
    Write(csv, c.csv);
    try {
      IdentifyStudy(LoadStudy(Write(c.name + ".json", StudyText(csv))));
      ADD_FAILURE() << c.name << ": no error";
    } catch (const LogError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << c.name << ": " << e.what();
    }
  }
  // The block's own errors, at their pointers.
  Write("good.csv", good);
  const auto spec_error = [&](const std::string& extra) -> std::string {
    try {
      LoadStudy(Write("block.json", StudyText("good.csv", extra)));
    } catch (const SpecError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(spec_error(R"(, "unknowns": ["link2", "elbow.Fv"])")
                .find("block.json: /identification/unknowns/1: no parameter, link or joint \"elbow.Fv\""),
            std::string::npos)
      << spec_error(R"(, "unknowns": ["link2", "elbow.Fv"])");
  EXPECT_NE(spec_error(R"(, "noise": [0.1, 0.2, 0.3])").find("/identification/noise: expected 2 numbers, one per joint"),
            std::string::npos);
  // Through the CLI.
  scaratune_test::CliResult r = Run("identify time.json --out out_time");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(scaratune_test::Lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("bad_time.csv:41: t = 0.038 does not increase"), std::string::npos) << r.err;
  Write("oe.json", StudyText("good.csv", R"(, "method": "output_error")"));
  r = Run("identify oe.json --out out_oe");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("oe.json: /identification/method: \"output_error\" is not yet implemented"), std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/out_time") || std::filesystem::exists(dir_ + "/out_oe"));
  // (A good log through the CLI, and its output against the schema: the ctest docs.output_schemas.)
}

// Without "robot", the block takes the plant's URDF (the file, not the plant's
// payload) and the plant's gravity; with neither, an error at /identification/robot.
TEST_F(Identify, TheRobotDefaultsToThePlantsUrdf) {
  const std::string urdf = RobotPath("scara_flange.urdf");
  const std::string plant = R"({"name": "plant_robot", "plant": {"robot": ")" + urdf +
                            R"(", "gravity": [0, -9.81, 0], "payload": {"mass": 0.5}},
    "scenarios": [{"name": "s", "reference": {"type": "step"}}], "controllers": [{"type": "backstepping"}],
    "identification": {"data": "log.csv"}})";
  const Study study = LoadStudy(Write("plant_robot.json", plant));
  ASSERT_TRUE(study.identification);
  EXPECT_EQ(study.identification->robot, urdf);
  EXPECT_EQ(study.identification->gravity, (std::array<double, 3>{0.0, -9.81, 0.0}));
  EXPECT_EQ(ResolvedDocument(study)["identification"]["robot"], urdf);  // resolve writes it out
  const std::string bare = R"({"name": "no_robot", "scenarios": [{"name": "s", "reference": {"type": "step"}}],
    "controllers": [{"type": "backstepping"}], "identification": {"data": "log.csv"}})";
  try {
    LoadStudy(Write("no_robot.json", bare));
    ADD_FAILURE() << "accepted an identification block without a robot";
  } catch (const SpecError& e) {
    EXPECT_EQ(e.pointer(), "/identification/robot") << e.what();
    EXPECT_NE(std::string(e.what()).find("a plant with a \"robot\""), std::string::npos) << e.what();
  }
}

}  // namespace identify_test
}  // namespace scaratune
