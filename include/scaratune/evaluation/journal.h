// The journal of a tune or pareto study: DIR/journal.jsonl, one JSON line per
// finished evaluation, each written with one write() as soon as it is known
// (a killed process loses only the evaluations in flight) and fsynced by a
// background thread (group commit: one fdatasync covers every line written
// before it, so the optimizer never waits for the disk; an fsync here costs
// about as much as a simulation), at most once per kSyncInterval: a line is
// on disk within that interval plus one fsync of being written.
//
//   line 1:  {"command": "tune", "scaratune_journal": 3, "study": "<hash>"}  (3: JournalFormatVersion())
//   then:    {"key": "tune/main/17", "values": [...], "result": {...}}
//
// A key names an evaluation by its place in the deterministic order of the
// study (sub-run / phase / index within the phase), not by time, so parallel
// restarts may interleave their lines. Resuming re-runs the study from the
// start; an evaluation whose key is in the journal with the same values (bit
// for bit) takes the stored result instead of simulating, so the results equal
// those of an uninterrupted run with the same spec. Doubles are stored in
// shortest round-trip form, non-finite ones as "inf", "-inf", "nan".
//
// Reading: a last line without its newline that does not parse (torn by a
// kill) is dropped with a warning and cut from the file; any other line that
// does not parse is a JournalError naming the line. An empty journal (killed
// before its header was written) resumes as a fresh one.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/cost.h"

namespace scaratune {

class JournalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Exact JSON of a double: shortest round-trip form, "inf", "-inf", "nan".
nlohmann::json JournalNumber(double v);
double JournalNumberFrom(const nlohmann::json& j);  // throws JournalError
// Exact JSON form of one run's metrics.
nlohmann::json JournalJson(const RunMetrics& metrics);
RunMetrics RunMetricsFromJournal(const nlohmann::json& j);  // throws JournalError
// Exact JSON form of a cost result (every field, metrics included).
nlohmann::json JournalJson(const CostResult& result);
CostResult CostResultFromJournal(const nlohmann::json& j);  // throws JournalError
// The text of JournalJson(result) (the same keys in the same order, numbers in
// shortest round-trip form), written without building the document: a journal
// line is written on the optimizer's thread for every evaluation.
std::string JournalText(const CostResult& result);

// The format a journal is written in (its header's "scaratune_journal"); a
// journal of another format is refused on resume. It changes with the fields
// a line stores (journal.cc).
int JournalFormatVersion();

// Identity of a study for the journal header: version, command, the spec as
// read and with its defaults resolved.
std::string StudyFingerprint(const std::string& command, const Study& study);

class Journal {
 public:
  // Opens `path`. Fresh: creates or truncates it and writes the header.
  // Resume: reads it (the header must carry `fingerprint`), keeps its entries
  // for Lookup and appends after them. Throws JournalError.
  Journal(const std::string& path, const std::string& command, const std::string& fingerprint, bool resume,
          std::string* warnings);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  // The stored result of `key` if the journal holds it with these values.
  // A key stored with other values counts as a mismatch and is not used.
  std::optional<CostResult> Lookup(const std::string& key, const std::vector<double>& values);
  // Appends one line; the background thread fsyncs it. Thread-safe. Never
  // throws (it runs inside optimizer callbacks): the first write error is
  // kept in error().
  void Append(const std::string& key, const std::vector<double>& values, const CostResult& result);
  static constexpr std::chrono::milliseconds kSyncInterval{50};
  // Returns once every line appended so far is on disk.
  void Sync();

  const std::string& path() const { return path_; }
  long entries_read() const { return static_cast<long>(entries_.size()); }
  long replayed() const { return replayed_.load(); }
  long appended() const { return appended_.load(); }
  long mismatches() const { return mismatches_.load(); }
  std::string error() const;  // empty while every line was written

 private:
  struct Entry {
    std::vector<double> values;
    CostResult result;
  };
  void WriteLine(const std::string& line);
  void SyncLoop();
  void SetError(const std::string& message);

  std::string path_;
  int fd_ = -1;
  std::map<std::string, Entry> entries_;  // read at open, never changed after
  mutable std::mutex write_mutex_;
  std::string error_;  // guarded by write_mutex_
  std::mutex sync_mutex_;
  std::condition_variable sync_wanted_;
  bool dirty_ = false, closing_ = false;  // guarded by sync_mutex_
  std::thread syncer_;
  std::atomic<long> replayed_{0}, appended_{0}, mismatches_{0};
};

// Evaluates `values` through the journal of `journal` (may be null): the
// stored result if `key` is in it, else a fresh evaluation that is appended.
// `executor`: where the runs go (a job's, RunExecutor::RunJobs); null: the evaluator's.
CostResult JournaledEvaluate(const Evaluator& evaluator, Journal* journal, const std::string& key,
                             const std::vector<double>& values, const RunExecutor* executor = nullptr);

// The batch form: each key is looked up, the misses are evaluated as one
// Evaluator::EvaluateBatch and appended in batch order once the batch is done,
// so the journal's lines do not depend on the thread or rank count. Cancelled
// results (a stopped executor) are not appended.
std::vector<CostResult> JournaledEvaluateBatch(const Evaluator& evaluator, Journal* journal,
                                               const std::vector<std::string>& keys,
                                               const std::vector<std::vector<double>>& batch);

}  // namespace scaratune
