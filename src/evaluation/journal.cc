#include "scaratune/evaluation/journal.h"

#include "scaratune/core/files.h"
#include "scaratune/core/version.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <type_traits>

namespace scaratune {

using nlohmann::json;

namespace {

// What a journal line stores: the metric table's names and kinds, the cost
// result's and the gradient's fields.
constexpr std::uint64_t JournalFieldsFingerprint() {
  return FieldsFingerprint(kCostGradientFields, FieldsFingerprint(kCostResultFields, MetricTableFingerprint()));
}

// The journal formats, oldest first: a format's version (in the header) and
// the fingerprint of the fields it stores. A changed metric table or cost
// result fails the static_assert below until a format is appended here with
// the fingerprint the compiler's message shows; a journal of another format
// is refused on resume.
struct JournalFormat {
  int version;
  std::uint64_t fields;
  const char* change;
};
constexpr JournalFormat kJournalFormats[] = {
    {1, 0, "the first format"},
    {2, 3045891737255040737u, "metrics carry saturation_fraction and torque_reversals"},
    {3, 17227321204061238187u, "torque_reversals counts crossings of its band (metrics.torque_reversal_band)"},
};
constexpr JournalFormat kJournalFormat = kJournalFormats[std::size(kJournalFormats) - 1];
constexpr int kJournalVersion = kJournalFormat.version;
static_assert(FingerprintIs<JournalFieldsFingerprint(), kJournalFormat.fields>::value);
// Whose a journal of another format is, for the message that refuses it.
std::string FormatAge(int version) {
  if (version > kJournalVersion) return "a newer scaratune's";
  std::string added;
  for (const JournalFormat& f : kJournalFormats) {
    if (f.version > version) added += std::string(added.empty() ? "" : "; ") + f.change;
  }
  return "an older scaratune's, without what came since: " + added;
}
static_assert(FieldsInKeyOrder(kCostResultFields) && FieldsInKeyOrder(kCostGradientFields),
              "JournalText writes the fields in their list's order, which must be nlohmann's (sorted) key order");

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
  json j = json::object();
  for (const MetricField<double>& f : kMetricTable<double>) {
    if (f.per_joint()) j[f.name] = f.is_nullable() ? ExactOptional(f.Of(m)) : Exact(*f.Of(m));
  }
  return j;
}

JointMetrics JointFrom(const json& j) {
  JointMetrics m;
  for (const MetricField<double>& f : kMetricTable<double>) {
    if (!f.per_joint()) continue;
    const json& v = j.at(f.name);
    f.Set(&m, f.is_nullable() ? ExactOptionalFrom(v) : std::optional<double>(ExactFrom(v)));
  }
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

int JournalFormatVersion() { return kJournalVersion; }

json JournalNumber(double v) { return Exact(v); }
double JournalNumberFrom(const json& j) { return ExactFrom(j); }

json JournalJson(const RunMetrics& m) {
  json j = {{"joints", {JointJson(m.joints[0]), JointJson(m.joints[1])}}, {"has_disturbance", m.has_disturbance}};
  for (const MetricField<double>& f : kMetricTable<double>) {
    if (!f.per_joint()) j[f.name] = Exact(*f.Of(m, 0));
  }
  if (!m.computed.IsAll()) j["computed"] = m.computed.Names();
  return j;
}

RunMetrics RunMetricsFromJournal(const json& m) {
  try {
    RunMetrics rm;
    rm.joints[0] = JointFrom(m.at("joints").at(0));
    rm.joints[1] = JointFrom(m.at("joints").at(1));
    for (const MetricField<double>& f : kMetricTable<double>) {
      if (!f.per_joint()) f.Set(&rm, 0, ExactFrom(m.at(f.name)));
    }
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

namespace {

// The fields of kCostResultFields and kCostGradientFields, one overload per
// type: to JSON (ToJournal), to text (Write, in textwriter below) and back (Read).
template <typename T>
struct IsOptional : std::false_type {};
template <typename T>
struct IsOptional<std::optional<T>> : std::true_type {};

// Whether a field of `owner` is stored (flags of cost.h).
template <typename F, typename M>
bool Stored(const F& field, const M& value, bool with_uncertainty) {
  if ((field.flags & kOnlyWithUncertainty) && !with_uncertainty) return false;
  if constexpr (IsOptional<M>::value) {
    return value.has_value();
  } else {
    return true;
  }
}

// Whether a journal document holds a field: an optional one or one of the
// kOnlyWithUncertainty group may be missing (the group as a whole).
template <typename Fields>
bool HasUncertaintyGroup(const json& j, const Fields& fields) {
  bool any = false;
  ForEachField(fields, [&](const auto& f) { any = any || ((f.flags & kOnlyWithUncertainty) && j.contains(f.name)); });
  return any;
}

json ToJournal(const CostGradient& g);  // the nested list's, below
void Read(const json& j, CostGradient* g);

json ToJournal(double v) { return Exact(v); }
json ToJournal(bool v) { return v; }
json ToJournal(long v) { return v; }
json ToJournal(const std::string& v) { return v; }
json ToJournal(const std::vector<double>& v) { return ExactArray(v); }
json ToJournal(const std::vector<std::vector<double>>& m) {
  json out = json::array();
  for (const std::vector<double>& row : m) out.push_back(ExactArray(row));
  return out;
}
json ToJournal(const std::vector<std::optional<double>>& v) {
  json out = json::array();
  for (const std::optional<double>& x : v) out.push_back(ExactOptional(x));
  return out;
}
json ToJournal(const std::map<std::pair<std::size_t, std::size_t>, RunMetrics>& runs) {
  json out = json::array();
  for (const auto& [run, m] : runs) {
    json entry = {{"scenario", run.first}, {"controller", run.second}};
    entry.update(JournalJson(m));
    out.push_back(entry);
  }
  return out;
}
template <typename C, typename Fields>
json FieldsToJournal(const C& c, const Fields& fields, bool with_uncertainty) {
  json j = json::object();
  ForEachField(fields, [&](const auto& f) {
    const auto& v = c.*f.member;
    if (!Stored(f, v, with_uncertainty)) return;
    if constexpr (IsOptional<std::decay_t<decltype(v)>>::value) {
      j[f.name] = ToJournal(*v);
    } else {
      j[f.name] = ToJournal(v);
    }
  });
  return j;
}
json ToJournal(const CostGradient& g) { return FieldsToJournal(g, kCostGradientFields, false); }

void Read(const json& j, double* v) { *v = ExactFrom(j); }
void Read(const json& j, bool* v) { *v = j.get<bool>(); }
void Read(const json& j, long* v) { *v = j.get<long>(); }
void Read(const json& j, std::string* v) { *v = j.get<std::string>(); }
void Read(const json& j, std::vector<double>* v) { *v = ExactArrayFrom(j); }
void Read(const json& j, std::vector<std::vector<double>>* m) {
  for (const json& row : j) m->push_back(ExactArrayFrom(row));
}
void Read(const json& j, std::vector<std::optional<double>>* v) {
  for (const json& x : j) v->push_back(ExactOptionalFrom(x));
}
void Read(const json& j, std::map<std::pair<std::size_t, std::size_t>, RunMetrics>* runs) {
  for (const json& m : j) {
    (*runs)[{m.at("scenario").get<std::size_t>(), m.at("controller").get<std::size_t>()}] = RunMetricsFromJournal(m);
  }
}
template <typename C, typename Fields>
void ReadFields(const json& j, const Fields& fields, C* c) {
  const bool with_uncertainty = HasUncertaintyGroup(j, fields);
  ForEachField(fields, [&](const auto& f) {
    auto& v = c->*f.member;
    if ((f.flags & kOnlyWithUncertainty) && !with_uncertainty) return;
    if constexpr (IsOptional<std::decay_t<decltype(v)>>::value) {
      if (!j.contains(f.name)) return;
      Read(j.at(f.name), &v.emplace());
    } else {
      Read(j.at(f.name), &v);
    }
  });
}
void Read(const json& j, CostGradient* g) { ReadFields(j, kCostGradientFields, g); }

}  // namespace

json JournalJson(const CostResult& r) { return FieldsToJournal(r, kCostResultFields, HasUncertainty(r)); }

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

// kMetricTable's indices in name order (the text's key order).
constexpr std::array<std::size_t, kMetricCount> MetricsByName() {
  std::array<std::size_t, kMetricCount> order{};
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    std::size_t k = i;
    for (; k > 0 && CompareNames(kMetricTable<double>[order[k - 1]].name, kMetricTable<double>[i].name) > 0; --k) {
      order[k] = order[k - 1];
    }
    order[k] = i;
  }
  return order;
}
constexpr std::array<std::size_t, kMetricCount> kMetricsByName = MetricsByName();

// A run's keys in the text: the journal's own and the metrics of the run, in name order.
enum RunKey : std::size_t { kComputedKey = kMetricCount, kControllerKey, kHasDisturbanceKey, kJointsKey, kScenarioKey };
constexpr const char* kRunKeyNames[] = {"computed", "controller", "has_disturbance", "joints", "scenario"};
constexpr std::size_t kRunKeyCount = std::size(kRunKeyNames) + kMetricCount - kJointMetricCount;
constexpr const char* RunKeyName(std::size_t key) {
  return key < kMetricCount ? kMetricTable<double>[key].name : kRunKeyNames[key - kMetricCount];
}
constexpr std::array<std::size_t, kRunKeyCount> RunKeysByName() {
  std::array<std::size_t, kRunKeyCount> order{};
  std::size_t n = 0;
  const auto insert = [&](std::size_t key) {
    std::size_t k = n++;
    for (; k > 0 && CompareNames(RunKeyName(order[k - 1]), RunKeyName(key)) > 0; --k) order[k] = order[k - 1];
    order[k] = key;
  };
  for (std::size_t i = 0; i < kMetricCount; ++i) {
    if (!kMetricTable<double>[i].per_joint()) insert(i);
  }
  for (std::size_t key = kComputedKey; key <= kScenarioKey; ++key) insert(key);
  return order;
}
constexpr std::array<std::size_t, kRunKeyCount> kRunKeysByName = RunKeysByName();

void WriteJoint(TextWriter& w, const JointMetrics& m) {
  w.Open('{');
  for (std::size_t i : kMetricsByName) {
    const MetricField<double>& f = kMetricTable<double>[i];
    if (!f.per_joint()) continue;
    w.Key(f.name);
    if (f.is_nullable()) {
      w.Optional(f.Of(m));
    } else {
      w.Number(*f.Of(m));
    }
  }
  w.Close('}');
}

void WriteRun(TextWriter& w, const std::pair<std::size_t, std::size_t>& run, const RunMetrics& m) {
  w.Open('{');
  for (std::size_t key : kRunKeysByName) {
    switch (key) {
      case kComputedKey:
        if (!m.computed.IsAll()) {
          w.Key("computed").Open('[');
          for (const std::string& name : m.computed.Names()) w.String(name);
          w.Close(']');
        }
        break;
      case kControllerKey:
        w.Key("controller").Integer(static_cast<long long>(run.second));
        break;
      case kHasDisturbanceKey:
        w.Key("has_disturbance").Bool(m.has_disturbance);
        break;
      case kJointsKey:
        w.Key("joints").Open('[');
        WriteJoint(w, m.joints[0]);
        WriteJoint(w, m.joints[1]);
        w.Close(']');
        break;
      case kScenarioKey:
        w.Key("scenario").Integer(static_cast<long long>(run.first));
        break;
      default:
        w.Key(kMetricTable<double>[key].name).Number(*kMetricTable<double>[key].Of(m, 0));
    }
  }
  w.Close('}');
}

void Write(TextWriter& w, const CostGradient& g);  // the nested list's, below

void Write(TextWriter& w, double v) { w.Number(v); }
void Write(TextWriter& w, bool v) { w.Bool(v); }
void Write(TextWriter& w, long v) { w.Integer(v); }
void Write(TextWriter& w, const std::string& v) { w.String(v); }
void Write(TextWriter& w, const std::vector<double>& v) { w.Numbers(v); }
void Write(TextWriter& w, const std::vector<std::vector<double>>& m) {
  w.Open('[');
  for (const std::vector<double>& row : m) w.Numbers(row);
  w.Close(']');
}
void Write(TextWriter& w, const std::vector<std::optional<double>>& v) {
  w.Open('[');
  for (const std::optional<double>& x : v) w.Optional(x);
  w.Close(']');
}
void Write(TextWriter& w, const std::map<std::pair<std::size_t, std::size_t>, RunMetrics>& runs) {
  w.Open('[');
  for (const auto& [run, m] : runs) WriteRun(w, run, m);
  w.Close(']');
}
template <typename C, typename Fields>
void WriteFields(TextWriter& w, const C& c, const Fields& fields, bool with_uncertainty) {
  w.Open('{');
  ForEachField(fields, [&](const auto& f) {
    const auto& v = c.*f.member;
    if (!Stored(f, v, with_uncertainty)) return;
    w.Key(f.name);
    if constexpr (IsOptional<std::decay_t<decltype(v)>>::value) {
      Write(w, *v);
    } else {
      Write(w, v);
    }
  });
  w.Close('}');
}
void Write(TextWriter& w, const CostGradient& g) { WriteFields(w, g, kCostGradientFields, false); }

}  // namespace

std::string JournalText(const CostResult& r) {
  std::string out;
  out.reserve(1024);
  TextWriter w(&out);
  WriteFields(w, r, kCostResultFields, HasUncertainty(r));
  return out;
}

CostResult CostResultFromJournal(const json& j) {
  try {
    CostResult r;
    ReadFields(j, kCostResultFields, &r);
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
      if (const int version = j.value("scaratune_journal", 0); version != kJournalVersion) {
        throw JournalError(where + ": journal format " + j["scaratune_journal"].dump() + " (" + FormatAge(version) +
                           "), this scaratune reads format " + std::to_string(kJournalVersion) +
                           "; run without --resume to start afresh");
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
