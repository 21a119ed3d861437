// Options of the pagmo2 backend (`"optimizer": {"library": "pagmo", ...}`):
// the algorithm, the population size, the number of generations, our seed
// (always passed: pagmo otherwise seeds from std::random_device) and the
// algorithm's own options, each with pagmo 2.18's default. Read by
// spec_optimizer.cc, run by pagmo_backend.h. An option left unset (nullopt)
// takes pagmo's default; one the algorithm does not have is a spec error.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scaratune/core/integer_range.h"

namespace scaratune {

enum class PagmoAlgorithm { kSade, kDe1220, kPsoGen, kGaco, kCmaes, kXnes, kNsga2, kMoead, kNspso };
const char* ToString(PagmoAlgorithm algorithm);
bool FromString(const std::string& name, PagmoAlgorithm* algorithm);
// "sade", "de1220", ... as one line for messages.
std::string PagmoAlgorithmList(bool multi_objective);
// Every algorithm, in the order of the table (and of messages).
std::vector<PagmoAlgorithm> PagmoAlgorithms();

bool IsMultiObjective(PagmoAlgorithm algorithm);  // nsga2, moead, nspso
// pagmo 2.18 has set_bfe for these: a generation is one parallel batch.
bool TakesBatches(PagmoAlgorithm algorithm);       // pso_gen, gaco, nsga2, nspso
// Takes the constraints itself (gaco); the others rank by the feasibility rule.
bool TakesConstraints(PagmoAlgorithm algorithm);
// Fewest individuals the algorithm accepts.
long MinimumPopulation(PagmoAlgorithm algorithm);

// One algorithm option: its name, the algorithms that have it, and the value
// read from the spec (unset: pagmo's default).
struct PagmoOption {
  std::string name;
  double value = 0.0;
};

inline constexpr IntegerRange kPagmoPopulationRange{1, 1000};
inline constexpr IntegerRange kPagmoGenerationsRange{1, 1000000L};

struct PagmoOptions {
  PagmoAlgorithm algorithm = PagmoAlgorithm::kSade;
  long population = 20;   // individuals; nsga2: a multiple of 4, at least 8
  long generations = 50;  // evaluations ≈ population · (generations + 1)
  std::uint64_t seed = 1;
  // The algorithm's own numeric options as given in the spec (name → value);
  // the backend passes them to the algorithm's constructor.
  std::vector<PagmoOption> options;
  std::string weight_generation = "grid";        // moead
  std::string decomposition = "tchebycheff";     // moead
  std::string diversity_mechanism = "crowding distance";  // nspso

  // The value of option `name` if the spec gives it, else `fallback`.
  double Option(const std::string& name, double fallback) const {
    for (const PagmoOption& o : options) {
      if (o.name == name) return o.value;
    }
    return fallback;
  }

  // The rules of the options, by their keys in the optimizer block:
  // "population" (its range, the algorithm's minimum, nsga2's multiple of 4),
  // "generations", "seed", each option of `options` by its name (one of the
  // algorithm's, in its range; gaco's "ker" at most the population, moead's
  // "neighbours" below it) and the string-valued ones of the algorithm
  // ("weight_generation", ...). pagmo's own verdict (a dry run) is the
  // backend's (search/study_check.h).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

// The numeric options of `algorithm` (for the spec reader, the backend and the docs).
struct PagmoOptionInfo {
  const char* name;
  bool integer;
  double lower, upper;  // inclusive range accepted
};
std::vector<PagmoOptionInfo> PagmoAlgorithmOptions(PagmoAlgorithm algorithm);

// The string-valued options of `algorithm` (moead's weight_generation and
// decomposition, nspso's diversity_mechanism) with the values each takes.
struct PagmoChoiceInfo {
  const char* name;
  std::vector<std::string> values;  // sorted
};
std::vector<PagmoChoiceInfo> PagmoAlgorithmChoices(PagmoAlgorithm algorithm);

// "sade, de1220": the algorithms that have option `name` (numeric or string-valued).
std::string PagmoOptionOwners(const std::string& name);

}  // namespace scaratune
