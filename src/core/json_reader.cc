#include "core/json_reader.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace scaratune {

using nlohmann::json;

std::string PointerToken(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

std::string Shown(const json& value) {
  std::string s = value.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

namespace {

// nlohmann-json's message without its "[json.exception.parse_error.101] " prefix.
std::string WithoutPrefix(const std::string& what) {
  const std::size_t pos = what.find("] ");
  return pos == std::string::npos ? what : what.substr(pos + 2);
}

// Where the parser is: one frame per open object or array, so that an error
// the parser raises (or the callback detects) can be given its JSON pointer.
class ParsePosition {
 public:
  std::string Pointer() const {
    std::string p;
    for (const Frame& f : frames_) p += "/" + (f.object ? PointerToken(f.key) : std::to_string(f.index));
    return p;
  }
  void Open(bool object) { frames_.push_back(Frame{object, {}, 0, {}}); }
  void Close() {
    frames_.pop_back();
    ElementDone();
  }
  // A key of the innermost object; false if that object already had it.
  bool Key(const std::string& key) {
    Frame& f = frames_.back();
    f.key = key;
    return f.keys.insert(key).second;
  }
  void ElementDone() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
  }

 private:
  struct Frame {
    bool object;
    std::string key;  // the current member of an object
    std::size_t index;  // the current element of an array
    std::set<std::string> keys;  // the keys of an object so far
  };
  std::vector<Frame> frames_;
};

}  // namespace

json ReadJsonFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw SpecError(path, "", "is a folder; expected a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SpecError(path, "", "cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();  // sets failbit on `text` for an empty file, which the parser then reports
  return ParseJsonText(text.str(), path);
}

json ParseJsonText(const std::string& text, const std::string& path) {
  ParsePosition at;
  const json::parser_callback_t track = [&](int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        at.Open(true);
        break;
      case json::parse_event_t::array_start:
        at.Open(false);
        break;
      case json::parse_event_t::key:
        if (!at.Key(parsed.get<std::string>())) {
          throw SpecError(path, at.Pointer(),
                          "duplicate key " + Shown(parsed) + "; expected each key at most once per object");
        }
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        at.Close();
        break;
      case json::parse_event_t::value:
        at.ElementDone();
        break;
    }
    return true;
  };
  try {
    return json::parse(text, track);
  } catch (const json::parse_error& e) {
    throw SpecError(path, "", "invalid JSON: " + WithoutPrefix(e.what()));
  } catch (const json::out_of_range& e) {
    // The lexer rejects a number beyond the range of a double ("number overflow
    // parsing '1e999'") before any callback sees it: `at` is at that value.
    const std::string what = e.what();
    const std::size_t open = what.find('\''), close = what.rfind('\'');
    const std::string token = open != std::string::npos && close > open ? what.substr(open + 1, close - open - 1) : WithoutPrefix(what);
    throw SpecError(path, at.Pointer(), "expected a finite number, got " + token + " (beyond the range of a double)");
  }
}

void JsonReader::CheckObject(const json& j, const std::string& pointer, const std::set<std::string>& allowed) const {
  if (!j.is_object()) Expected(pointer, j, "an object");
  for (const auto& item : j.items()) {
    if (!allowed.count(item.key())) {
      std::string list;
      for (const std::string& k : allowed) list += (list.empty() ? "" : ", ") + k;
      Fail(pointer + "/" + PointerToken(item.key()),
           "unknown key " + json(item.key()).dump() + " (allowed here: " + list + ")");
    }
  }
}

void JsonReader::CheckObject(const json& j, const std::string& pointer,
                             std::initializer_list<const char*> allowed) const {
  if (!j.is_object()) Expected(pointer, j, "an object");
  for (const auto& item : j.items()) {
    const std::string& key = item.key();
    const auto known = [&](const char* k) { return key == k; };
    if (std::none_of(allowed.begin(), allowed.end(), known)) {
      CheckObject(j, pointer, std::set<std::string>(allowed.begin(), allowed.end()));
    }
  }
}

double JsonReader::Number(const json& j, const std::string& pointer) const {
  if (!j.is_number() || j.is_boolean()) Expected(pointer, j, "a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) Expected(pointer, j, "a finite number");
  return v;
}

double JsonReader::Positive(const json& j, const std::string& pointer) const {
  const double v = Number(j, pointer);
  if (!(v > 0.0)) Expected(pointer, j, "a positive number");
  return v;
}

double JsonReader::NonNegative(const json& j, const std::string& pointer) const {
  const double v = Number(j, pointer);
  if (!(v >= 0.0)) Expected(pointer, j, "a non-negative number");
  return v;
}

long JsonReader::Integer(const json& j, const std::string& pointer, long lo, long hi) const {
  const std::string what = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!j.is_number() || j.is_boolean()) Expected(pointer, j, what);
  const double v = j.get<double>();
  if (!std::isfinite(v) || std::floor(v) != v || v < static_cast<double>(lo) || v > static_cast<double>(hi)) {
    Expected(pointer, j, what);
  }
  return static_cast<long>(v);
}

std::string JsonReader::String(const json& j, const std::string& pointer) const {
  if (!j.is_string()) Expected(pointer, j, "a string");
  return j.get<std::string>();
}

const char* const kNameRule =
    "a name of 1-64 letters, digits, '_', '-' or '.', not starting with '.' and without \"__\" (the CSV file "
    "separator)";

bool IsValidName(const std::string& s) {
  bool ok = !s.empty() && s.size() <= 64 && s.find("__") == std::string::npos && s[0] != '.';
  for (char c : s) ok = ok && IsNameChar(c);
  return ok;
}

std::string JsonReader::Name(const json& j, const std::string& pointer) const {
  const std::string s = String(j, pointer);
  if (!IsValidName(s)) Expected(pointer, j, kNameRule);
  return s;
}

namespace {

std::vector<std::string> PointerTokens(const std::string& pointer) {
  std::vector<std::string> tokens;
  std::size_t pos = 0;
  while (pos < pointer.size() && pointer[pos] == '/') {
    const std::size_t next = pointer.find('/', pos + 1);
    tokens.push_back(pointer.substr(pos + 1, next == std::string::npos ? std::string::npos : next - pos - 1));
    pos = next == std::string::npos ? pointer.size() : next;
  }
  return tokens;
}

// Edit distance between two sequences: insertions and deletions cost 1, a
// substitution sub(x, y).
template <typename Seq, typename Sub>
double EditDistance(const Seq& a, const Seq& b, const Sub& sub) {
  std::vector<double> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<double>(j);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    double diag = row[0];
    row[0] = static_cast<double>(i);
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const double up = row[j];
      row[j] = std::min({row[j] + 1.0, row[j - 1] + 1.0, diag + sub(a[i - 1], b[j - 1])});
      diag = up;
    }
  }
  return row[b.size()];
}

double Levenshtein(const std::string& a, const std::string& b) {
  return EditDistance(a, b, [](char x, char y) { return x == y ? 0.0 : 1.0; });
}

// Tokens: a substitution costs 2·(spelling distance)/(longer length).
double TokenDistance(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  return EditDistance(a, b, [](const std::string& x, const std::string& y) {
    const std::size_t len = std::max(x.size(), y.size());
    return len == 0 ? 0.0 : 2.0 * Levenshtein(x, y) / static_cast<double>(len);
  });
}

void NumericLeaves(const nlohmann::json& j, const std::string& prefix, std::vector<std::string>* out) {
  if (j.is_number()) {
    out->push_back(prefix);
  } else if (j.is_object()) {
    for (const auto& item : j.items()) {
      NumericLeaves(item.value(), prefix + "/" + PointerToken(item.key()), out);
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) NumericLeaves(j[i], prefix + "/" + std::to_string(i), out);
  }
}

}  // namespace

std::string NearestNumericPointer(const nlohmann::json& doc, const std::string& pointer) {
  std::vector<std::string> leaves;
  NumericLeaves(doc, "", &leaves);
  const std::vector<std::string> want = PointerTokens(pointer);
  std::string best;
  double best_d = 0.0, best_chars = 0.0;
  for (const std::string& leaf : leaves) {
    const double d = TokenDistance(want, PointerTokens(leaf));
    const double chars = Levenshtein(pointer, leaf);
    if (best.empty() || d < best_d || (d == best_d && chars < best_chars)) {
      best = leaf;
      best_d = d;
      best_chars = chars;
    }
  }
  return best;
}

}  // namespace scaratune
