// Field lists: a struct's fields by name and member pointer, so that each
// codec of the struct (journal JSON and text, wire bytes) loops over one list
// instead of naming every field, and compile-time fingerprints of such lists
// for the versions of the formats that store them (a changed list changes the
// fingerprint, and a static_assert asks for a new version).
#pragma once

#include <cstddef>
#include <cstdint>
#include <tuple>

namespace scaratune {

template <typename C, typename M>
struct Field {
  using Class = C;
  using Member = M;
  const char* name;
  M C::*member;
  unsigned flags = 0;  // the list's own meaning (when a codec writes the field, ...)
};

template <typename C, typename M>
constexpr Field<C, M> MakeField(const char* name, M C::*member, unsigned flags = 0) {
  return {name, member, flags};
}

// f(field) for each Field of a tuple, in order.
template <typename Tuple, typename F>
constexpr void ForEachField(const Tuple& fields, F&& f) {
  std::apply([&](const auto&... field) { (f(field), ...); }, fields);
}

// FNV-1a, 64 bit, at compile time: a text's bytes and then a 0 byte (so that
// the names "ab", "c" and "a", "bc" differ), continuing from `h`.
inline constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;
constexpr std::uint64_t FnvByte(std::uint64_t h, unsigned char c) { return (h ^ c) * 1099511628211ull; }
constexpr std::uint64_t FnvText(const char* text, std::uint64_t h = kFnvOffset) {
  for (; *text; ++text) h = FnvByte(h, static_cast<unsigned char>(*text));
  return FnvByte(h, 0);
}
constexpr std::uint64_t FnvNumber(std::uint64_t v, std::uint64_t h = kFnvOffset) {
  for (int i = 0; i < 8; ++i) h = FnvByte(h, static_cast<unsigned char>(v >> (8 * i)));
  return h;
}

// The names and flags of a tuple of Fields, in order.
template <typename Tuple>
constexpr std::uint64_t FieldsFingerprint(const Tuple& fields, std::uint64_t h = kFnvOffset) {
  ForEachField(fields, [&h](const auto& f) { h = FnvNumber(f.flags, FnvText(f.name, h)); });
  return h;
}

constexpr int CompareNames(const char* a, const char* b) {
  for (; *a && *a == *b; ++a, ++b) {
  }
  return static_cast<unsigned char>(*a) - static_cast<unsigned char>(*b);
}

// True if the names of a tuple of Fields increase strictly (nlohmann's key order).
template <typename Tuple>
constexpr bool FieldsInKeyOrder(const Tuple& fields) {
  const char* last = nullptr;
  bool sorted = true;
  ForEachField(fields, [&](const auto& f) {
    if (last && CompareNames(last, f.name) >= 0) sorted = false;
    last = f.name;
  });
  return sorted;
}

// static_assert(FingerprintIs<computed, recorded>::value): on a mismatch the
// compiler's message names this template with both numbers, the computed one
// first, so the new fingerprint can be copied from it.
template <std::uint64_t Computed, std::uint64_t Recorded>
struct FingerprintIs {
  static_assert(Computed == Recorded,
                "a field list changed: its format needs a new version with this fingerprint (see the caller)");
  static constexpr bool value = Computed == Recorded;
};

}  // namespace scaratune
