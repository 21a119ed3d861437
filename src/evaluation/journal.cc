#include "scaratune/evaluation/journal.h"

#include "scaratune/core/files.h"
#include "scaratune/core/version.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace scaratune {

using nlohmann::json;

namespace {

// 2: metrics carry saturation_fraction and torque_reversals.
constexpr int kJournalVersion = 2;

json Exact(double v) {
  if (std::isfinite(v)) return v;
  if (std::isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

double ExactFrom(const json& j) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    const std::string& s = j.get_ref<const std::string&>();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
  }
  throw JournalError("expected a number, \"inf\", \"-inf\" or \"nan\", got " + j.dump());
}

json ExactOptional(const std::optional<double>& v) { return v ? Exact(*v) : json(nullptr); }

std::optional<double> ExactOptionalFrom(const json& j) {
  if (j.is_null()) return std::nullopt;
  return ExactFrom(j);
}

json ExactArray(const std::vector<double>& values) {
  json a = json::array();
  for (double v : values) a.push_back(Exact(v));
  return a;
}

std::vector<double> ExactArrayFrom(const json& j) {
  if (!j.is_array()) throw JournalError("expected an array, got " + j.dump());
  std::vector<double> out;
  for (const json& v : j) out.push_back(ExactFrom(v));
  return out;
}

json JointJson(const JointMetrics& m) {
  return {{"rise_time", ExactOptional(m.rise_time)},
          {"settling_time", ExactOptional(m.settling_time)},
          {"overshoot", ExactOptional(m.overshoot)},
          {"steady_state_error", Exact(m.steady_state_error)},
          {"max_abs_error", Exact(m.max_abs_error)},
          {"iae", Exact(m.iae)},
          {"ise", Exact(m.ise)},
          {"itae", Exact(m.itae)},
          {"peak_torque", Exact(m.peak_torque)},
          {"saturation_fraction", Exact(m.saturation_fraction)},
          {"torque_reversals", Exact(m.torque_reversals)},
          {"peak_deviation", ExactOptional(m.peak_deviation)},
          {"recovery_time", ExactOptional(m.recovery_time)},
          {"iae_after", ExactOptional(m.iae_after)}};
}

JointMetrics JointFrom(const json& j) {
  JointMetrics m;
  m.rise_time = ExactOptionalFrom(j.at("rise_time"));
  m.settling_time = ExactOptionalFrom(j.at("settling_time"));
  m.overshoot = ExactOptionalFrom(j.at("overshoot"));
  m.steady_state_error = ExactFrom(j.at("steady_state_error"));
  m.max_abs_error = ExactFrom(j.at("max_abs_error"));
  m.iae = ExactFrom(j.at("iae"));
  m.ise = ExactFrom(j.at("ise"));
  m.itae = ExactFrom(j.at("itae"));
  m.peak_torque = ExactFrom(j.at("peak_torque"));
  m.saturation_fraction = ExactFrom(j.at("saturation_fraction"));
  m.torque_reversals = ExactFrom(j.at("torque_reversals"));
  m.peak_deviation = ExactOptionalFrom(j.at("peak_deviation"));
  m.recovery_time = ExactOptionalFrom(j.at("recovery_time"));
  m.iae_after = ExactOptionalFrom(j.at("iae_after"));
  return m;
}

std::string Fnv1a64(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

}  // namespace

json JournalNumber(double v) { return Exact(v); }
double JournalNumberFrom(const json& j) { return ExactFrom(j); }

json JournalJson(const RunMetrics& m) {
  json j = {{"joints", {JointJson(m.joints[0]), JointJson(m.joints[1])}},
            {"control_energy", Exact(m.control_energy)},
            {"has_disturbance", m.has_disturbance}};
  if (!m.computed.IsAll()) j["computed"] = m.computed.Names();
  return j;
}

RunMetrics RunMetricsFromJournal(const json& m) {
  try {
    RunMetrics rm;
    rm.joints[0] = JointFrom(m.at("joints").at(0));
    rm.joints[1] = JointFrom(m.at("joints").at(1));
    rm.control_energy = ExactFrom(m.at("control_energy"));
    rm.has_disturbance = m.at("has_disturbance").get<bool>();
    if (m.contains("computed")) {
      rm.computed = MetricSet();
      for (const json& name : m.at("computed")) {
        if (!rm.computed.Add(name.get<std::string>())) throw JournalError("unknown metric " + name.dump());
      }
    }
    return rm;
  } catch (const json::exception& e) {
    throw JournalError(std::string("not journal metrics: ") + e.what());
  }
}

json JournalJson(const CostResult& r) {
  json metrics = json::array();
  for (const auto& [run, m] : r.metrics) {
    json entry = {{"scenario", run.first}, {"controller", run.second}};
    entry.update(JournalJson(m));
    metrics.push_back(entry);
  }
  json j = {{"cost", Exact(r.cost)},
            {"objective_terms", ExactArray(r.objective_terms)},
            {"constraint_values", ExactArray(r.constraint_values)},
            {"feasible", r.feasible},
            {"failed", r.failed},
            {"failure", r.failure},
            {"failure_kind", r.failure_kind},
            {"metrics", metrics}};
  if (r.gradient) {  // only gradient evaluations (gradient.h)
    const auto rows = [](const std::vector<std::vector<double>>& m) {
      json out = json::array();
      for (const std::vector<double>& row : m) out.push_back(ExactArray(row));
      return out;
    };
    j["gradient"] = {{"cost", ExactArray(r.gradient->cost)},
                     {"objective_terms", rows(r.gradient->objective_terms)},
                     {"constraint_values", rows(r.gradient->constraint_values)},
                     {"not_differentiable", r.gradient->not_differentiable}};
  }
  if (!r.uncertain_values.empty()) {  // only studies with terms over the uncertainty set
    json values = json::array();
    for (const std::optional<double>& v : r.uncertain_values) values.push_back(ExactOptional(v));
    j["uncertain_values"] = values;
    j["failed_samples"] = r.failed_samples;
  }
  return j;
}

namespace {

// JSON text of the journal's documents, keys in nlohmann's (sorted) order.
class TextWriter {
 public:
  explicit TextWriter(std::string* out) : out_(*out) {}

  TextWriter& Key(const char* key) {
    Separate();
    out_ += '"';
    out_ += key;  // the journal's own keys: nothing to escape
    out_ += "\":";
    fresh_ = true;
    return *this;
  }
  void Number(double v) {
    Separate();
    if (!std::isfinite(v)) {  // Exact()'s strings for what JSON has no number for
      out_ += Exact(v).dump();
      return;
    }
    char buf[32];
    const std::to_chars_result r = std::to_chars(buf, buf + sizeof(buf), v);
    out_.append(buf, r.ptr);
    // "-0" or "3" would read back as integers (-0.0 losing its sign): ".0" as nlohmann writes.
    if (std::find_if(buf, r.ptr, [](char c) { return c == '.' || c == 'e'; }) == r.ptr) out_ += ".0";
  }
  void Optional(const std::optional<double>& v) {
    if (v) {
      Number(*v);
    } else {
      Raw("null");
    }
  }
  void Numbers(const std::vector<double>& values) {
    Open('[');
    for (double v : values) Number(v);
    Close(']');
  }
  void Integer(long long v) { Raw(std::to_string(v)); }
  void Bool(bool v) { Raw(v ? "true" : "false"); }
  void String(const std::string& s) { Raw(json(s).dump()); }
  void Open(char c) {
    Separate();
    out_ += c;
    fresh_ = true;
  }
  void Close(char c) {
    out_ += c;
    fresh_ = false;
  }

 private:
  void Raw(const std::string& text) {
    Separate();
    out_ += text;
  }
  void Separate() {
    if (!fresh_) out_ += ',';
    fresh_ = false;
  }

  std::string& out_;
  bool fresh_ = true;
};

void WriteJoint(TextWriter& w, const JointMetrics& m) {
  w.Open('{');
  w.Key("iae").Number(m.iae);
  w.Key("iae_after").Optional(m.iae_after);
  w.Key("ise").Number(m.ise);
  w.Key("itae").Number(m.itae);
  w.Key("max_abs_error").Number(m.max_abs_error);
  w.Key("overshoot").Optional(m.overshoot);
  w.Key("peak_deviation").Optional(m.peak_deviation);
  w.Key("peak_torque").Number(m.peak_torque);
  w.Key("recovery_time").Optional(m.recovery_time);
  w.Key("rise_time").Optional(m.rise_time);
  w.Key("saturation_fraction").Number(m.saturation_fraction);
  w.Key("settling_time").Optional(m.settling_time);
  w.Key("steady_state_error").Number(m.steady_state_error);
  w.Key("torque_reversals").Number(m.torque_reversals);
  w.Close('}');
}

}  // namespace

std::string JournalText(const CostResult& r) {
  std::string out;
  out.reserve(1024);
  TextWriter w(&out);
  w.Open('{');
  w.Key("constraint_values").Numbers(r.constraint_values);
  w.Key("cost").Number(r.cost);
  w.Key("failed").Bool(r.failed);
  if (!r.uncertain_values.empty()) w.Key("failed_samples").Integer(r.failed_samples);
  w.Key("failure").String(r.failure);
  w.Key("failure_kind").String(r.failure_kind);
  w.Key("feasible").Bool(r.feasible);
  if (r.gradient) {
    const auto rows = [&](const std::vector<std::vector<double>>& m) {
      w.Open('[');
      for (const std::vector<double>& row : m) w.Numbers(row);
      w.Close(']');
    };
    w.Key("gradient").Open('{');
    w.Key("constraint_values");
    rows(r.gradient->constraint_values);
    w.Key("cost").Numbers(r.gradient->cost);
    w.Key("not_differentiable").String(r.gradient->not_differentiable);
    w.Key("objective_terms");
    rows(r.gradient->objective_terms);
    w.Close('}');
  }
  w.Key("metrics").Open('[');
  for (const auto& [run, m] : r.metrics) {
    w.Open('{');
    if (!m.computed.IsAll()) {
      w.Key("computed").Open('[');
      for (const std::string& name : m.computed.Names()) w.String(name);
      w.Close(']');
    }
    w.Key("control_energy").Number(m.control_energy);
    w.Key("controller").Integer(static_cast<long long>(run.second));
    w.Key("has_disturbance").Bool(m.has_disturbance);
    w.Key("joints").Open('[');
    WriteJoint(w, m.joints[0]);
    WriteJoint(w, m.joints[1]);
    w.Close(']');
    w.Key("scenario").Integer(static_cast<long long>(run.first));
    w.Close('}');
  }
  w.Close(']');
  w.Key("objective_terms").Numbers(r.objective_terms);
  if (!r.uncertain_values.empty()) {
    w.Key("uncertain_values").Open('[');
    for (const std::optional<double>& v : r.uncertain_values) w.Optional(v);
    w.Close(']');
  }
  w.Close('}');
  return out;
}

CostResult CostResultFromJournal(const json& j) {
  try {
    CostResult r;
    r.cost = ExactFrom(j.at("cost"));
    r.objective_terms = ExactArrayFrom(j.at("objective_terms"));
    r.constraint_values = ExactArrayFrom(j.at("constraint_values"));
    r.feasible = j.at("feasible").get<bool>();
    r.failed = j.at("failed").get<bool>();
    r.failure = j.at("failure").get<std::string>();
    r.failure_kind = j.at("failure_kind").get<std::string>();
    for (const json& m : j.at("metrics")) {
      r.metrics[{m.at("scenario").get<std::size_t>(), m.at("controller").get<std::size_t>()}] = RunMetricsFromJournal(m);
    }
    if (j.contains("gradient")) {
      const json& g = j.at("gradient");
      const auto rows = [](const json& m) {
        std::vector<std::vector<double>> out;
        for (const json& row : m) out.push_back(ExactArrayFrom(row));
        return out;
      };
      r.gradient = CostGradient{ExactArrayFrom(g.at("cost")), rows(g.at("objective_terms")),
                                rows(g.at("constraint_values")), g.at("not_differentiable").get<std::string>()};
    }
    if (j.contains("uncertain_values")) {
      for (const json& v : j.at("uncertain_values")) r.uncertain_values.push_back(ExactOptionalFrom(v));
      r.failed_samples = j.at("failed_samples").get<long>();
    }
    return r;
  } catch (const json::exception& e) {
    throw JournalError(std::string("not a journal result: ") + e.what());
  }
}

std::string StudyFingerprint(const std::string& command, const Study& study) {
  // The resolved document has every default but no tuning or pareto block; the source has those.
  return Fnv1a64(std::string(Version()) + "\n" + command + "\n" + ResolvedJson(study).dump() + "\n" +
                 study.source.dump());
}

// Long: resuming is one pass over the file (header, entries, a torn last line cut off) whose line
// number and good length every error and the final truncation share; the codecs are issue 25 item 2's.
Journal::Journal(const std::string& path, const std::string& command, const std::string& fingerprint, bool resume,
                 std::string* warnings)
    : path_(path) {
  const json header = {{"scaratune_journal", kJournalVersion}, {"command", command}, {"study", fingerprint}};
  if (!resume) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) throw JournalError("cannot create " + path + ": " + std::strerror(errno));
    WriteLine(header.dump());
    if (!error_.empty() || ::fsync(fd_) != 0) throw JournalError("cannot write " + path + ": " + std::strerror(errno));
    FsyncFolderOf(path);
    syncer_ = std::thread(&Journal::SyncLoop, this);
    return;
  }

  std::ifstream in(path, std::ios::binary);
  if (!in) throw JournalError("no journal to resume: cannot read " + path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  std::size_t good_length = 0;  // bytes up to the end of the last good line
  bool newline_missing = false;
  long line_number = 0;
  for (std::size_t begin = 0; begin < text.size();) {
    ++line_number;
    const std::size_t end = text.find('\n', begin);
    const bool complete = end != std::string::npos;
    const std::string line = text.substr(begin, (complete ? end : text.size()) - begin);
    const std::string where = path + " line " + std::to_string(line_number);
    json j;
    try {
      j = json::parse(line);
    } catch (const json::parse_error& e) {
      if (!complete) {
        if (warnings) {
          *warnings += "warning: " + where + " is incomplete (the study was killed while writing it); dropped\n";
        }
        break;
      }
      throw JournalError(where + ": not valid JSON (" + e.what() + "); the journal is corrupt");
    }
    if (line_number == 1) {
      if (!j.is_object() || !j.contains("scaratune_journal")) {
        throw JournalError(where + ": not a scaratune journal header");
      }
      if (j.value("scaratune_journal", 0) != kJournalVersion) {
        throw JournalError(where + ": journal format " + j["scaratune_journal"].dump() + ", this scaratune reads " +
                           std::to_string(kJournalVersion) + "; run without --resume to start afresh");
      }
      if (j.value("command", std::string()) != command || j.value("study", std::string()) != fingerprint) {
        throw JournalError(path + " was written by `" + j.value("command", std::string("?")) +
                           "` of another study (the spec or its resolved defaults changed); run without --resume "
                           "to start afresh");
      }
    } else {
      try {
        Entry entry;
        entry.values = ExactArrayFrom(j.at("values"));
        entry.result = CostResultFromJournal(j.at("result"));
        const std::string key = j.at("key").get<std::string>();
        const auto [it, inserted] = entries_.emplace(key, std::move(entry));
        if (!inserted) throw JournalError("key \"" + key + "\" appears twice");
      } catch (const json::exception& e) {
        throw JournalError(where + ": not a journal entry (" + e.what() + ")");
      } catch (const JournalError& e) {
        throw JournalError(where + ": " + e.what());
      }
    }
    good_length = complete ? end + 1 : text.size();
    newline_missing = !complete;
    if (!complete) break;
    begin = end + 1;
  }
  if (line_number == 0 && warnings) {
    *warnings += "warning: " + path + " is empty (the study was killed as it started); starting afresh\n";
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) throw JournalError("cannot open " + path + ": " + std::strerror(errno));
  if (good_length < text.size() && ::ftruncate(fd_, static_cast<off_t>(good_length)) != 0) {
    throw JournalError("cannot cut the torn line of " + path + ": " + std::strerror(errno));
  }
  if (::lseek(fd_, 0, SEEK_END) < 0) throw JournalError("cannot seek in " + path + ": " + std::strerror(errno));
  if (good_length == 0) {
    WriteLine(header.dump());  // the header itself was torn
  } else if (newline_missing) {
    WriteLine("");
  }
  if (!error_.empty() || ::fsync(fd_) != 0) throw JournalError("cannot write " + path + ": " + std::strerror(errno));
  syncer_ = std::thread(&Journal::SyncLoop, this);
}

Journal::~Journal() {
  if (syncer_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(sync_mutex_);
      closing_ = true;
    }
    sync_wanted_.notify_one();
    syncer_.join();
  }
  if (fd_ >= 0) {
    ::fsync(fd_);
    ::close(fd_);
  }
}

void Journal::SetError(const std::string& message) {
  std::lock_guard<std::mutex> lock(write_mutex_);
  if (error_.empty()) error_ = message;
}

void Journal::SyncLoop() {
  std::unique_lock<std::mutex> lock(sync_mutex_);
  for (;;) {
    sync_wanted_.wait(lock, [this] { return dirty_ || closing_; });
    if (!dirty_) return;
    dirty_ = false;
    lock.unlock();
    if (::fdatasync(fd_) != 0) SetError("cannot fsync " + path_ + ": " + std::strerror(errno));
    lock.lock();
    // Lines come every few hundred µs; an fsync each time kept one core of
    // two busy in the kernel. Closing does not wait: the destructor syncs.
    sync_wanted_.wait_for(lock, kSyncInterval, [this] { return closing_; });
  }
}

void Journal::Sync() {
  if (::fdatasync(fd_) != 0) SetError("cannot fsync " + path_ + ": " + std::strerror(errno));
}

// Caller holds write_mutex_ (or is the constructor).
void Journal::WriteLine(const std::string& line) {
  const std::string data = line + "\n";
  std::size_t written = 0;
  while (written < data.size()) {
    const ssize_t n = ::write(fd_, data.data() + written, data.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (error_.empty()) error_ = "cannot write " + path_ + ": " + std::strerror(errno);
      return;
    }
    written += static_cast<std::size_t>(n);
  }
  if (syncer_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(sync_mutex_);
      dirty_ = true;
    }
    sync_wanted_.notify_one();
  }
}

std::optional<CostResult> Journal::Lookup(const std::string& key, const std::vector<double>& values) {
  const auto it = entries_.find(key);
  if (it == entries_.end()) return std::nullopt;
  if (!SameBits(it->second.values, values)) {
    ++mismatches_;
    return std::nullopt;
  }
  ++replayed_;
  return it->second.result;
}

void Journal::Append(const std::string& key, const std::vector<double>& values, const CostResult& result) {
  // {"key", "result", "values"}: the order nlohmann's objects keep.
  std::string line = "{\"key\":" + json(key).dump() + ",\"result\":" + JournalText(result) + ",\"values\":";
  TextWriter(&line).Numbers(values);
  line += '}';
  std::lock_guard<std::mutex> lock(write_mutex_);
  if (entries_.count(key)) return;  // a mismatched replay: the line is there already
  WriteLine(line);
  ++appended_;
}

std::string Journal::error() const {
  std::lock_guard<std::mutex> lock(write_mutex_);
  return error_;
}

CostResult JournaledEvaluate(const Evaluator& evaluator, Journal* journal, const std::string& key,
                             const std::vector<double>& values, const RunExecutor* executor) {
  if (journal) {
    if (std::optional<CostResult> stored = journal->Lookup(key, values)) return *std::move(stored);
  }
  CostResult result = executor ? evaluator.Evaluate(values, *executor) : evaluator.Evaluate(values);
  // A cancelled evaluation was never run: a resumed study must run it.
  if (journal && !IsCancelled(result)) journal->Append(key, values, result);
  return result;
}

std::vector<CostResult> JournaledEvaluateBatch(const Evaluator& evaluator, Journal* journal,
                                               const std::vector<std::string>& keys,
                                               const std::vector<std::vector<double>>& batch) {
  std::vector<CostResult> out(batch.size());
  std::vector<std::size_t> misses;
  std::vector<std::vector<double>> todo;
  for (std::size_t i = 0; i < batch.size(); ++i) {
    if (journal) {
      if (std::optional<CostResult> stored = journal->Lookup(keys[i], batch[i])) {
        out[i] = *std::move(stored);
        continue;
      }
    }
    misses.push_back(i);
    todo.push_back(batch[i]);
  }
  if (todo.empty()) return out;
  std::vector<CostResult> fresh = evaluator.EvaluateBatch(todo);
  for (std::size_t k = 0; k < misses.size(); ++k) {
    out[misses[k]] = std::move(fresh[k]);
    if (journal && !IsCancelled(out[misses[k]])) journal->Append(keys[misses[k]], batch[misses[k]], out[misses[k]]);
  }
  return out;
}

}  // namespace scaratune
