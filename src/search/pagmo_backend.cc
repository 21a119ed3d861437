#include "scaratune/search/pagmo_backend.h"

#include "scaratune/core/json_number.h"
#include "scaratune/evaluation/journal.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/de1220.hpp>
#include <pagmo/algorithms/gaco.hpp>
#include <pagmo/algorithms/moead.hpp>
#include <pagmo/algorithms/nsga2.hpp>
#include <pagmo/algorithms/nspso.hpp>
#include <pagmo/algorithms/pso_gen.hpp>
#include <pagmo/algorithms/sade.hpp>
#include <pagmo/algorithms/xnes.hpp>
#include <pagmo/bfe.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/utils/generic.hpp>

namespace scaratune {

using nlohmann::json;
using pagmo::vector_double;

namespace {

// Thrown from a one-at-a-time fitness call once control.stop is set: pagmo has
// no other way out of evolve(); the records so far are kept.
struct StopRequested {};

// The state of one run, shared by every copy pagmo makes of the problem.
class Context {
 public:
  Context(const Evaluator& evaluator, const TuningOptions& tuning, const VectorProblem& problem,
          const TuneControl& control, const std::string& label, std::vector<EvaluationRecord>* records)
      : evaluator_(evaluator),
        problem_(problem),
        control_(control),
        label_(label),
        records_(records),
        native_constraints_(TakesConstraints(tuning.optimizer.pagmo.algorithm)),
        bound_(problem.objectives.size(), tuning.failure_cost) {}

  std::size_t objectives() const { return problem_.objectives.size(); }
  std::size_t fitness_size() const { return objectives() + (native_constraints_ ? problem_.constraints.size() : 0); }

  void StartGeneration(long generation) {
    generation_ = generation;
    index_ = 0;
  }

  // Candidates of the unit cube → pagmo fitness vectors, through the journal.
  std::vector<vector_double> Evaluate(const std::vector<vector_double>& units, bool batch) {
    if (!batch && control_.stop && control_.stop->load()) throw StopRequested{};
    std::vector<std::string> keys;
    std::vector<std::vector<double>> values;
    for (const vector_double& u : units) {
      keys.push_back(label_ + "/gen " + std::to_string(generation_) + "/" + std::to_string(index_++));
      values.push_back(evaluator_.space().Values(u));
    }
    std::vector<CostResult> results;
    if (batch) {
      results = JournaledEvaluateBatch(evaluator_, control_.journal, keys, values);
    } else {
      results.push_back(JournaledEvaluate(evaluator_, control_.journal, keys[0], values[0]));
    }
    // A stopped executor cancels what it had not run: the generation is not ranked.
    for (const CostResult& r : results) {
      if (IsCancelled(r)) throw StopRequested{};
    }
    const std::size_t first = records_->size();
    for (std::size_t i = 0; i < results.size(); ++i) {
      EvaluationRecord rec;
      rec.evaluation = static_cast<long>(records_->size()) + 1;
      rec.values = std::move(values[i]);
      rec.result = std::move(results[i]);
      records_->push_back(std::move(rec));
    }
    // The bounds of the feasibility rule see the whole batch before it is ranked.
    for (std::size_t i = first; i < records_->size(); ++i) {
      const CostResult& r = (*records_)[i].result;
      if (!Feasible(r)) continue;
      for (std::size_t k = 0; k < objectives(); ++k) {
        const double f = problem_.objectives[k](r);
        if (std::isfinite(f)) bound_[k] = std::max(bound_[k], 2.0 * std::abs(f));
      }
    }
    std::vector<vector_double> out;
    for (std::size_t i = first; i < records_->size(); ++i) out.push_back(Fitness((*records_)[i].result));
    return out;
  }

  bool Feasible(const CostResult& r) const {
    if (r.failed) return false;
    for (const auto& g : problem_.constraints) {
      if (!(g(r) <= 0.0)) return false;
    }
    return true;
  }

 private:
  vector_double Fitness(const CostResult& r) const {
    vector_double f(fitness_size());
    const std::size_t m = objectives();
    if (native_constraints_) {
      for (std::size_t k = 0; k < m; ++k) f[k] = r.failed ? 2.0 * bound_[k] : problem_.objectives[k](r);
      for (std::size_t i = 0; i < problem_.constraints.size(); ++i) {
        f[m + i] = r.failed ? 1.0 : problem_.constraints[i](r);
      }
    } else if (Feasible(r)) {
      for (std::size_t k = 0; k < m; ++k) f[k] = problem_.objectives[k](r);
    } else {
      double violation = 0.0;
      for (const auto& g : problem_.constraints) violation += std::max(0.0, g(r));
      const double rank = r.failed || !std::isfinite(violation) ? 2.0 : 1.0 + 0.5 * violation / (1.0 + violation);
      for (std::size_t k = 0; k < m; ++k) f[k] = rank * bound_[k];
    }
    for (std::size_t k = 0; k < f.size(); ++k) {
      if (!std::isfinite(f[k])) f[k] = k < m ? 2.0 * bound_[k] : 1.0;
    }
    return f;
  }

  const Evaluator& evaluator_;
  const VectorProblem& problem_;
  const TuneControl& control_;
  std::string label_;
  std::vector<EvaluationRecord>* records_;
  bool native_constraints_;
  std::vector<double> bound_;  // B_k of the feasibility rule
  long generation_ = 0, index_ = 0;
};

// The pagmo problem: the unit cube, our objectives (and for gaco the
// constraints). Without a context (PagmoCheck) every fitness is zero.
struct Udp {
  Context* context = nullptr;
  std::size_t dimension = 1, objectives = 1, constraints = 0;

  vector_double fitness(const vector_double& x) const {
    if (!context) return vector_double(objectives + constraints, 0.0);
    return context->Evaluate({x}, /*batch=*/false)[0];
  }
  std::pair<vector_double, vector_double> get_bounds() const {
    return {vector_double(dimension, 0.0), vector_double(dimension, 1.0)};
  }
  vector_double::size_type get_nobj() const { return objectives; }
  vector_double::size_type get_nic() const { return constraints; }
  std::string get_name() const { return "scaratune study"; }
};

// The UDBFE: one call = one generation, handed to Evaluator::EvaluateBatch.
struct GenerationBfe {
  vector_double operator()(const pagmo::problem& p, const vector_double& dvs) const {
    const Udp* udp = p.extract<Udp>();
    const std::size_t n = p.get_nx(), nf = p.get_nf();
    const std::size_t count = n ? dvs.size() / n : 0;
    if (!udp || !udp->context) return vector_double(count * nf, 0.0);
    std::vector<vector_double> units(count);
    for (std::size_t i = 0; i < count; ++i) units[i].assign(dvs.begin() + i * n, dvs.begin() + (i + 1) * n);
    vector_double out;
    out.reserve(count * nf);
    for (const vector_double& f : udp->context->Evaluate(units, /*batch=*/true)) out.insert(out.end(), f.begin(), f.end());
    return out;
  }
  std::string get_name() const { return "scaratune EvaluateBatch"; }
};

pagmo::algorithm MakeAlgorithm(const PagmoOptions& o, unsigned generations) {
  const unsigned seed = static_cast<unsigned>(o.seed);
  const auto opt = [&](const char* name, double fallback) { return o.Option(name, fallback); };
  const auto uopt = [&](const char* name, double fallback) { return static_cast<unsigned>(opt(name, fallback)); };
  const double population = static_cast<double>(o.population);
  // pagmo's ftol/xtol tests are off (0): the budget is the generations.
  switch (o.algorithm) {
    case PagmoAlgorithm::kSade:
      return pagmo::algorithm{pagmo::sade(generations, uopt("variant", 2), uopt("variant_adptv", 1), 0.0, 0.0,
                                          /*memory=*/true, seed)};
    case PagmoAlgorithm::kDe1220:
      return pagmo::algorithm{pagmo::de1220(generations, pagmo::de1220_statics<void>::allowed_variants,
                                            uopt("variant_adptv", 1), 0.0, 0.0, /*memory=*/true, seed)};
    case PagmoAlgorithm::kPsoGen: {
      pagmo::pso_gen a(generations, opt("omega", 0.7298), opt("eta1", 2.05), opt("eta2", 2.05), opt("max_vel", 0.5),
                       uopt("variant", 5), uopt("neighb_type", 2), uopt("neighb_param", 4), /*memory=*/true, seed);
      a.set_bfe(pagmo::bfe{GenerationBfe{}});
      return pagmo::algorithm{a};
    }
    case PagmoAlgorithm::kGaco: {
      pagmo::gaco a(generations, uopt("ker", std::min(63.0, population)), opt("q", 1.0), opt("oracle", 0.0),
                    opt("acc", 0.01), /*threshold=*/1u, uopt("n_gen_mark", 7), /*impstop=*/100000u,
                    /*evalstop=*/100000u, opt("focus", 0.0), /*memory=*/true, seed);
      a.set_bfe(pagmo::bfe{GenerationBfe{}});
      return pagmo::algorithm{a};
    }
    case PagmoAlgorithm::kCmaes:
      return pagmo::algorithm{pagmo::cmaes(generations, opt("cc", -1), opt("cs", -1), opt("c1", -1), opt("cmu", -1),
                                           opt("sigma0", 0.5), 0.0, 0.0, /*memory=*/true, /*force_bounds=*/true,
                                           seed)};
    case PagmoAlgorithm::kXnes:
      return pagmo::algorithm{pagmo::xnes(generations, opt("eta_mu", -1), opt("eta_sigma", -1), opt("eta_b", -1),
                                          opt("sigma0", -1), 0.0, 0.0, /*memory=*/true, /*force_bounds=*/true, seed)};
    case PagmoAlgorithm::kNsga2: {
      pagmo::nsga2 a(generations, opt("cr", 0.95), opt("eta_c", 10.0), opt("m", 0.01), opt("eta_m", 50.0), seed);
      a.set_bfe(pagmo::bfe{GenerationBfe{}});
      return pagmo::algorithm{a};
    }
    case PagmoAlgorithm::kMoead:
      return pagmo::algorithm{pagmo::moead(generations, o.weight_generation, o.decomposition,
                                           static_cast<pagmo::population::size_type>(
                                               opt("neighbours", std::min(20.0, population - 1.0))),
                                           opt("CR", 1.0), opt("F", 0.5), opt("eta_m", 20.0), opt("realb", 0.9),
                                           uopt("limit", 2), /*preserve_diversity=*/true, seed)};
    case PagmoAlgorithm::kNspso: {
      pagmo::nspso a(generations, opt("omega", 0.6), opt("c1", 2.0), opt("c2", 2.0), opt("chi", 1.0),
                     opt("v_coeff", 0.5), uopt("leader_selection_range", 60), o.diversity_mechanism,
                     /*memory=*/true, seed);
      a.set_bfe(pagmo::bfe{GenerationBfe{}});
      return pagmo::algorithm{a};
    }
  }
  throw std::invalid_argument("unknown pagmo algorithm");
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}


// A run's details before it starts: the algorithm, whether candidates go as
// one batch, the population and how constraints are handled.
json RunDetails(const PagmoOptions& o, const VectorProblem& problem, bool batch) {
  json details = {{"algorithm", ToString(o.algorithm)},
                  {"batch_evaluation", batch},
                  {"population", o.population},
                  {"constraints", problem.constraints.empty()    ? "none"
                                  : TakesConstraints(o.algorithm) ? "native"
                                                                  : "feasibility rule"}};
  if (!batch) {
    details["note"] = std::string(ToString(o.algorithm)) +
                      " has no batch fitness evaluator in pagmo 2.18: candidates are evaluated one at a time";
  }
  return details;
}

// The log of a run's generations: for each, the best and median first
// objective of its evaluations, how many were feasible and the best feasible
// so far; the records' index where it ended (run->generation_ends); progress.
class GenerationLog {
 public:
  GenerationLog(const Context& context, const VectorProblem& problem, const PagmoOptions& o,
                const TuneControl& control, const std::vector<EvaluationRecord>& records, PopulationRun* run)
      : context_(context), problem_(problem), o_(o), control_(control), records_(records), run_(run),
        first_record_(static_cast<long>(records.size())) {}

  // Generation g took the records from `begin` on.
  void Close(long g, std::size_t begin) {
    double best, median;
    long feasible;
    BestOf(begin, records_.size(), &best, &median, &feasible);
    best_so_far_ = std::min(best_so_far_, best);
    generations_.push_back({{"generation", g},
                            {"evaluations", records_.size()},
                            {"best", NumberOrNull(best)},
                            {"median", NumberOrNull(median)},
                            {"feasible", feasible},
                            {"best_so_far", NumberOrNull(best_so_far_)}});
    run_->generation_ends.push_back(records_.size());
    if (control_.progress) {
      TuneProgress progress;
      progress.phase = std::string(ToString(o_.algorithm)) + " generation " + std::to_string(g) + " of " +
                       std::to_string(o_.generations);
      progress.done = static_cast<long>(records_.size());
      progress.budget = first_record_ + o_.population * (o_.generations + 1);
      if (std::isfinite(best_so_far_)) progress.best_feasible_cost = best_so_far_;
      control_.progress(progress);
    }
  }
  const json& generations() const { return generations_; }

 private:
  void BestOf(std::size_t begin, std::size_t end, double* best, double* median, long* feasible) const {
    std::vector<double> all;
    *best = std::numeric_limits<double>::infinity();
    *feasible = 0;
    for (std::size_t i = begin; i < end; ++i) {
      const CostResult& r = records_[i].result;
      const double f = problem_.objectives[0](r);
      all.push_back(f);
      if (context_.Feasible(r)) {
        ++*feasible;
        *best = std::min(*best, f);
      }
    }
    *median = Median(all);
  }

  const Context& context_;
  const VectorProblem& problem_;
  const PagmoOptions& o_;
  const TuneControl& control_;
  const std::vector<EvaluationRecord>& records_;
  PopulationRun* run_;
  const long first_record_;
  double best_so_far_ = std::numeric_limits<double>::infinity();
  json generations_ = json::array();
};

}  // namespace

PopulationRun MinimizeWithPagmo(const Evaluator& evaluator, const TuningOptions& tuning, const VectorProblem& problem,
                                const std::vector<double>& start_values, const TuneControl& control,
                                const std::string& label, std::vector<EvaluationRecord>* records) {
  const PagmoOptions& o = tuning.optimizer.pagmo;
  const std::size_t n = evaluator.space().size();
  Context context(evaluator, tuning, problem, control, label, records);
  Udp udp;
  udp.context = &context;
  udp.dimension = n;
  udp.objectives = problem.objectives.size();
  udp.constraints = TakesConstraints(o.algorithm) ? problem.constraints.size() : 0;
  const pagmo::problem prob{udp};
  const bool batch = TakesBatches(o.algorithm);

  PopulationRun run;
  run.details = RunDetails(o, problem, batch);
  GenerationLog log(context, problem, o, control, *records, &run);

  long done = 0;
  try {
    pagmo::algorithm algorithm = MakeAlgorithm(o, 1u);
    // Generation 0: the start point and population − 1 points from our seed, one batch.
    std::mt19937 rng(static_cast<std::mt19937::result_type>(o.seed));
    std::vector<vector_double> initial{evaluator.space().Units(start_values)};
    for (long i = 1; i < o.population; ++i) initial.push_back(pagmo::random_decision_vector(prob, rng));
    context.StartGeneration(0);
    const std::size_t begin0 = records->size();
    std::vector<vector_double> fitness;
    if (batch) {
      fitness = context.Evaluate(initial, true);
    } else {
      for (const vector_double& x : initial) fitness.push_back(context.Evaluate({x}, false)[0]);
    }
    pagmo::population pop{prob, 0u, static_cast<unsigned>(o.seed)};
    for (std::size_t i = 0; i < initial.size(); ++i) pop.push_back(initial[i], fitness[i]);
    log.Close(0, begin0);
    run.reason = "generations_done";
    for (long g = 1; g <= o.generations; ++g) {
      if (control.stop && control.stop->load()) {
        run.reason = "interrupted";
        break;
      }
      context.StartGeneration(g);
      const std::size_t begin = records->size();
      pop = algorithm.evolve(pop);
      log.Close(g, begin);
      done = g;
    }
  } catch (const StopRequested&) {
    run.reason = "interrupted";
  } catch (const std::exception& e) {
    run.reason = std::string("failure: ") + e.what();
  }
  run.details["generations_done"] = done;
  run.details["generations"] = log.generations();
  run.message = std::string(ToString(o.algorithm)) + ": " + std::to_string(done) + " of " +
                std::to_string(o.generations) + " generations of " + std::to_string(o.population) +
                (batch ? ", each evaluated as one batch" : ", one candidate at a time");
  return run;
}

void CapPagmoEvaluations(long cap, PagmoOptions* o) {
  if (cap <= 0) return;
  long floor = MinimumPopulation(o->algorithm);
  floor = std::max(floor, static_cast<long>(o->Option("ker", 0)));
  if (o->algorithm == PagmoAlgorithm::kMoead) floor = std::max(floor, static_cast<long>(o->Option("neighbours", 0)) + 1);
  long population = std::max(floor, std::min(o->population, cap));
  if (o->algorithm == PagmoAlgorithm::kNsga2) population = (population + 3) / 4 * 4;
  o->population = std::min(o->population, population);
  o->generations = std::min(o->generations, std::max(1L, cap / o->population - 1));
}

std::string PagmoStrategyDescription(const PagmoOptions& o) {
  return std::string(ToString(o.algorithm)) + ": " + std::to_string(o.generations) + " generations of " +
         std::to_string(o.population) + " (" + std::to_string(o.population * (o.generations + 1)) + " evaluations), " +
         (TakesBatches(o.algorithm) ? "each generation one batch" : "one candidate at a time");
}

std::string PagmoCheck(const PagmoOptions& options, std::size_t dimension, std::size_t objectives,
                       std::size_t constraints) {
  try {
    Udp udp;
    udp.dimension = std::max<std::size_t>(dimension, 1);
    udp.objectives = objectives;
    udp.constraints = TakesConstraints(options.algorithm) ? constraints : 0;
    const pagmo::problem prob{udp};
    pagmo::population pop{prob, 0u, 1u};
    std::mt19937 rng(1);
    for (long i = 0; i < options.population; ++i) {
      pop.push_back(pagmo::random_decision_vector(prob, rng), vector_double(prob.get_nf(), 0.0));
    }
    MakeAlgorithm(options, 1u).evolve(pop);
  } catch (const std::exception& e) {
    std::string what = e.what();
    // pagmo's messages carry "function: ... where: file, line" framing: keep the reason.
    const std::size_t at = what.find("what: ");
    if (at != std::string::npos) what = what.substr(at + 6);
    while (!what.empty() && (what.back() == '\n' || what.back() == ' ')) what.pop_back();
    return what.empty() ? "rejected by pagmo" : what;
  }
  return "";
}

}  // namespace scaratune
