// Strict reading of JSON input files (study files, regression files), internal
// to the library. Every error is a SpecError naming the file, the JSON pointer
// (RFC 6901) of the field, the value found and what was expected:
//  - ReadJsonFile / ParseJsonText: syntax errors with line and column; duplicate keys and
//    numbers that overflow a double (1e999) with their pointer;
//  - JsonReader: typed field access, each read naming its pointer.
#pragma once

#include <array>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "scaratune/core/integer_range.h"
#include "scaratune/core/spec_error.h"

namespace scaratune {

// RFC 6901: '~' becomes "~0" and '/' becomes "~1" inside a reference token.
std::string PointerToken(const std::string& key);

// A character a name may hold (see JsonReader::Name): names become parts of file names.
inline bool IsNameChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
}

// A name usable in file names (JsonReader::Name): 1-64 of A-Za-z0-9_-.
// without a leading '.' or "__" (the CSV file separator); kNameRule says so
// in messages ("expected " + kNameRule + ", got ...").
bool IsValidName(const std::string& name);
extern const char* const kNameRule;

// A value as shown in a message: its JSON text, cut to 60 characters.
std::string Shown(const nlohmann::json& value);

// Reads and parses a JSON file. Rejects what nlohmann-json would accept
// silently or report without a location: a key given twice in one object (it
// keeps the last) and a number outside the range of a double.
nlohmann::json ReadJsonFile(const std::string& path);

// The same checks on JSON text already in memory; `file` is used in messages only.
nlohmann::json ParseJsonText(const std::string& text, const std::string& file);

class JsonReader {
 public:
  explicit JsonReader(std::string file) : file_(std::move(file)) {}
  const std::string& file() const { return file_; }

  [[noreturn]] void Fail(const std::string& pointer, const std::string& message) const {
    throw SpecError(file_, pointer, message);
  }
  [[noreturn]] void Expected(const std::string& pointer, const nlohmann::json& value, const std::string& what) const {
    Fail(pointer, "expected " + what + ", got " + Shown(value));
  }

  // `j` is an object with no key outside `allowed`.
  void CheckObject(const nlohmann::json& j, const std::string& pointer, const std::set<std::string>& allowed) const;
  // The same for a fixed list (no set built on the way: candidates re-read controllers).
  void CheckObject(const nlohmann::json& j, const std::string& pointer, std::initializer_list<const char*> allowed) const;

  // Present and not null (null means "not set").
  static bool Has(const nlohmann::json& obj, const char* key) { return obj.contains(key) && !obj.at(key).is_null(); }

  double Number(const nlohmann::json& j, const std::string& pointer) const;  // finite
  double Positive(const nlohmann::json& j, const std::string& pointer) const;
  double NonNegative(const nlohmann::json& j, const std::string& pointer) const;
  // An integral number in [lo, hi]; 10.5, -1 or "100" are errors, never truncated.
  long Integer(const nlohmann::json& j, const std::string& pointer, long lo, long hi) const;
  // The same in an option's range (integer_range.h).
  long Integer(const nlohmann::json& j, const std::string& pointer, IntegerRange range) const {
    return Integer(j, pointer, range.lo, range.hi);
  }
  std::string String(const nlohmann::json& j, const std::string& pointer) const;
  // A name usable in file names: 1-64 of A-Za-z0-9_-. without a leading '.' or "__".
  std::string Name(const nlohmann::json& j, const std::string& pointer) const;

  template <std::size_t N, typename Check>
  std::array<double, N> Array(const nlohmann::json& j, const std::string& pointer, const Check& check) const {
    if (!j.is_array() || j.size() != N) Expected(pointer, j, "an array of " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = check(j[i], pointer + "/" + std::to_string(i));
    return out;
  }
  // A per-joint pair: [j1, j2], or one number for both joints.
  std::array<double, 2> Pair(const nlohmann::json& j, const std::string& pointer, bool positive) const {
    const auto check = [&](const nlohmann::json& v, const std::string& p) {
      return positive ? Positive(v, p) : NonNegative(v, p);
    };
    if (j.is_number()) {
      const double v = check(j, pointer);
      return {v, v};
    }
    if (!j.is_array() || j.size() != 2) {
      Expected(pointer, j, std::string("a ") + (positive ? "positive" : "non-negative") +
                               " number or an array of 2 (one per joint)");
    }
    return Array<2>(j, pointer, check);
  }
  // An enumeration by its name, through the FromString(name, Enum*) of its header.
  template <typename Enum>
  Enum Choice(const nlohmann::json& j, const std::string& pointer, const std::string& options) const {
    Enum e{};
    if (!j.is_string() || !FromString(j.get<std::string>(), &e)) Expected(pointer, j, "one of " + options);
    return e;
  }

 private:
  std::string file_;
};

// The numeric leaf of `doc` whose pointer is nearest to `pointer` (token-wise
// edit distance, a substitution weighted by the spelling difference), e.g.
// "/controllers/0/backstepping/k1/0" for "/controllers/0/k1/0" on a hybrid;
// "" if `doc` has no numeric leaf.
std::string NearestNumericPointer(const nlohmann::json& doc, const std::string& pointer);

}  // namespace scaratune
