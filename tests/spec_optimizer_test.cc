// The reader of the pagmo optimizer block (src/study/spec_optimizer.cc): every bad
// field is a SpecError at its own pointer (exit 2 from the CLI), good ones
// land in PagmoOptions.
#include <gtest/gtest.h>

#include <string>

#include "scaratune/search/study_check.h"
#include "scaratune/study/spec.h"
#include "test_util.h"

namespace spec_optimizer_test {

using nlohmann::json;
using namespace scaratune;

constexpr const char* kFile = "spec_optimizer_test.json";

json Base(const json& optimizer) {
  return {{"scenarios", json::array({{{"name", "step"}, {"reference", {{"type", "step"}, {"target", {1, 1}}}}}})},
          {"controllers", json::array({{{"name", "bs"}, {"type", "backstepping"}}})},
          {"tuning",
           {{"parameters", json::array({{{"path", "/controllers/0/k1/0"}, {"lower", 100}, {"upper", 2000}},
                                        {{"path", "/controllers/0/k1/1"}, {"lower", 100}, {"upper", 2000}}})},
            {"objective", json::array({{{"metric", "iae"}, {"joint", "sum"}}})},
            {"optimizer", optimizer}}}};
}

json WithPareto(json doc, const std::string& method) {
  doc["tuning"].erase("objective");
  doc["pareto"] = {{"objectives", json::array({{{"metric", "iae"}}, {{"metric", "peak_torque"}}})}, {"method", method}};
  return doc;
}

// The SpecError's pointer and a part of its message, or "" if it parsed.
std::pair<std::string, std::string> Error(const json& doc) {
  try {
    ParseSearchableStudy(doc, kFile);  // the reader's rules and the backends' (study_check.h)
  } catch (const SpecError& e) {
    return {e.pointer(), e.what()};
  }
  return {"", ""};
}

#define EXPECT_FAILS_AT(doc, pointer, part)                                         \
  do {                                                                              \
    const auto error = Error(doc);                                                  \
    EXPECT_EQ(error.first, pointer) << error.second;                                \
    EXPECT_NE(error.second.find(part), std::string::npos) << error.second;          \
    EXPECT_NE(error.second.find(kFile), std::string::npos) << error.second;         \
  } while (0)

TEST(SpecPagmo, ReadsTheAlgorithmAndItsOptions) {
  const Study s = ParseStudy(Base({{"library", "pagmo"}, {"algorithm", "pso_gen"}, {"population", 12},
                                   {"generations", 7}, {"seed", 9}, {"omega", 0.5}, {"variant", 6}}),
                             kFile);
  const OptimizerOptions& o = s.tuning->optimizer;
  EXPECT_EQ(o.library, OptimizerLibrary::kPagmo);
  EXPECT_EQ(o.pagmo.algorithm, PagmoAlgorithm::kPsoGen);
  EXPECT_EQ(o.pagmo.population, 12);
  EXPECT_EQ(o.pagmo.generations, 7);
  EXPECT_EQ(o.pagmo.seed, 9u);
  EXPECT_EQ(o.pagmo.Option("omega", 0.7298), 0.5);
  EXPECT_EQ(o.pagmo.Option("variant", 5), 6.0);
  EXPECT_EQ(o.pagmo.Option("eta1", 2.05), 2.05) << "unset: pagmo's default";
  // Defaults: sade, 20 individuals, 50 generations, seed 1.
  const Study d = ParseStudy(Base({{"library", "pagmo"}}), kFile);
  EXPECT_EQ(d.tuning->optimizer.pagmo.algorithm, PagmoAlgorithm::kSade);
  EXPECT_EQ(d.tuning->optimizer.pagmo.population, 20);
  EXPECT_EQ(d.tuning->optimizer.pagmo.generations, 50);
  EXPECT_EQ(d.tuning->optimizer.pagmo.seed, 1u);
}

TEST(SpecPagmo, BadFieldsFailAtTheirPointer) {
  const std::string p = "/tuning/optimizer";
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "ga"}}), p + "/algorithm", "\"ga\"");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "sade"}, {"population", 5}}), p + "/population",
                  "at least 7");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "sade"}, {"population", 0}}), p + "/population", "0");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "sade"}, {"ker", 5}}), p + "/ker",
                  "an option of gaco, not of sade");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "sade"}, {"omega", 0.5}}), p + "/omega",
                  "an option of pso_gen, nspso, not of sade");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"max_evaluations", 100}}), p + "/max_evaluations", "unknown key");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "pso_gen"}, {"omega", 2}}), p + "/omega", "[0, 1]");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "pso_gen"}, {"variant", 2.5}}), p + "/variant", "2.5");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "gaco"}, {"population", 10}, {"ker", 11}}), p + "/ker",
                  "exceeds the population 10");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"generations", 0}}), p + "/generations", "0");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"seed", -1}}), p + "/seed", "-1");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "nsga2"}}), p + "/algorithm", "multi-objective");
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "moead"}, {"weight_generation", "lattice"}}),
                  p + "/weight_generation", "\"lattice\"");
  // pagmo's own check (cc is -1 for automatic or in [0, 1]), reported at the option it names.
  EXPECT_FAILS_AT(Base({{"library", "pagmo"}, {"algorithm", "cmaes"}, {"cc", -0.5}}), p + "/cc", "pagmo rejects cmaes");
  EXPECT_FAILS_AT(Base({{"library", "torch"}}), p + "/library", "\"pagmo\"");
}

TEST(SpecPagmo, ParetoMethodsTakeThePagmoBlock) {
  const std::string p = "/tuning/optimizer";
  const Study s = ParseStudy(WithPareto(Base({{"library", "pagmo"}, {"population", 16}, {"cr", 0.9}}), "nsga2"), kFile);
  EXPECT_EQ(s.pareto->method, ParetoMethod::kNsga2);
  EXPECT_EQ(s.tuning->optimizer.pagmo.algorithm, PagmoAlgorithm::kNsga2) << "the method is the algorithm";
  EXPECT_EQ(s.tuning->optimizer.pagmo.Option("cr", 0.95), 0.9);
  EXPECT_FAILS_AT(WithPareto(Base({{"library", "pagmo"}, {"population", 10}}), "nsga2"), p + "/population",
                  "multiple of 4");
  EXPECT_FAILS_AT(WithPareto(Base({{"library", "pagmo"}, {"population", 4}}), "nsga2"), p + "/population",
                  "at least 8");
  EXPECT_FAILS_AT(WithPareto(Base({{"library", "pagmo"}, {"neighbours", 3}}), "nsga2"), p + "/neighbours",
                  "an option of moead, not of nsga2");
  EXPECT_FAILS_AT(WithPareto(Base({{"library", "pagmo"}, {"algorithm", "sade"}}), "nsga2"), p + "/algorithm",
                  "the pareto method is \"nsga2\"");
  EXPECT_FAILS_AT(WithPareto(Base({{"library", "nlopt"}}), "nsga2"), p + "/library", "needs \"library\": \"pagmo\"");
  EXPECT_FAILS_AT(WithPareto(Base({{"library", "pagmo"}}), "epsilon_constraint"), p + "/library", "NLopt");
  EXPECT_FAILS_AT(WithPareto(Base({{"library", "pagmo"}, {"population", 20}, {"neighbours", 20}}), "moead"),
                  p + "/neighbours", "below the population 20");
  EXPECT_FAILS_AT(WithPareto(Base({{"library", "pagmo"}}), "spea2"), "/pareto/method", "nsga2");
}

class SpecPagmoCli : public scaratune_test::CliTest {};

TEST_F(SpecPagmoCli, ValidateExitsTwoNamingThePointer) {
  const struct {
    json doc;
    std::string pointer;
  } cases[] = {{Base({{"library", "pagmo"}, {"algorithm", "annealing"}}), "/tuning/optimizer/algorithm"},
               {WithPareto(Base({{"library", "pagmo"}, {"population", 18}}), "nsga2"), "/tuning/optimizer/population"},
               {Base({{"library", "pagmo"}, {"algorithm", "cmaes"}, {"cr", 0.5}}), "/tuning/optimizer/cr"}};
  for (const auto& c : cases) {
    const std::string spec = Write("spec.json", c.doc.dump(1));
    const scaratune_test::CliResult r = Run("validate spec.json");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(c.pointer), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "");
  }
}

}  // namespace spec_optimizer_test
