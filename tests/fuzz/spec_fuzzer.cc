// libFuzzer target for the study loader: JSON text -> ParseJsonText -> ParseStudy.
//
// Oracle: any input either parses into a Study or is rejected by a SpecError
// whose file is ours and whose pointer names a field of the document or a
// missing key of one of its objects. Any other exception, crash, sanitizer
// report or failed invariant is a finding (abort). For every accepted study,
// the resolved document (all defaults written out, plus the source's tuning and
// pareto blocks, whose pointers refer to it), saved as text and read again,
// must give the same study: ResolvedJson is a fixed point and the tuning
// parameters are unchanged.
//
// Built by -DSCARATUNE_BUILD_FUZZERS=ON with clang; run by scripts/test on a
// seed corpus of the project's study files (docs/development/testing.md).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <nlohmann/json.hpp>

#include "../../src/core/json_reader.h"
#include "scaratune/study/spec.h"

namespace {

constexpr const char* kFile = "fuzz/input.json";

[[noreturn]] void Finding(const std::string& what, const std::string& detail) {
  std::fprintf(stderr, "spec_fuzzer finding: %s\n%s\n", what.c_str(), detail.c_str());
  std::abort();
}

void CheckPointer(const nlohmann::json* document, const scaratune::SpecError& e) {
  if (e.file() != kFile) Finding("SpecError names another file", e.what());
  if (document == nullptr || e.pointer().empty()) return;
  // The pointer names the offending field or, for a missing field, a key of
  // an existing object: its parent must be an object.
  nlohmann::json::json_pointer pointer;
  try {
    pointer = nlohmann::json::json_pointer(e.pointer());
  } catch (const nlohmann::json::exception&) {
    Finding("SpecError pointer is not an RFC 6901 pointer", e.what());
  }
  try {
    if (!document->contains(pointer) &&
        !(document->contains(pointer.parent_pointer()) && document->at(pointer.parent_pointer()).is_object())) {
      Finding("SpecError pointer names neither a field nor a missing key of an object", e.what());
    }
  } catch (const nlohmann::json::exception&) {
    Finding("SpecError pointer cannot be looked up", e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json document;
  try {
    document = scaratune::ParseJsonText(text, kFile);
  } catch (const scaratune::SpecError& e) {
    // A duplicate key's pointer must name the key in the document nlohmann-json
    // itself would read (it keeps the last); an overflowing number has no such
    // document (nlohmann-json rejects it).
    const nlohmann::json lenient = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    CheckPointer(lenient.is_discarded() ? nullptr : &lenient, e);
    return 0;
  } catch (const std::exception& e) {
    Finding("ParseJsonText threw a non-SpecError", e.what());
  }
  scaratune::Study study;
  try {
    study = scaratune::ParseStudy(document, kFile);
  } catch (const scaratune::SpecError& e) {
    CheckPointer(&document, e);
    return 0;
  } catch (const std::exception& e) {
    Finding("ParseStudy threw a non-SpecError", e.what());
  }
  // Through text, as a user would save and reload it: dump() writes doubles
  // with round-trip precision.
  const nlohmann::json resolved = scaratune::ResolvedDocument(study);
  try {
    const scaratune::Study again = scaratune::ParseStudy(scaratune::ParseJsonText(resolved.dump(), kFile), kFile);
    if (scaratune::ResolvedDocument(again) != resolved) {
      Finding("ResolvedJson is not a fixed point", resolved.dump() + "\n" + scaratune::ResolvedDocument(again).dump());
    }
    if (study.tuning.has_value() != again.tuning.has_value()) Finding("tuning block lost", resolved.dump());
    if (study.tuning) {
      const auto& a = study.tuning->parameters;
      const auto& b = again.tuning->parameters;
      bool same = a.size() == b.size();
      for (std::size_t i = 0; same && i < a.size(); ++i) {
        same = a[i].path == b[i].path && a[i].lower == b[i].lower && a[i].upper == b[i].upper &&
               a[i].scale == b[i].scale && a[i].initial == b[i].initial;
      }
      if (!same) Finding("tuning parameters differ after the round trip", resolved.dump());
    }
  } catch (const std::exception& e) {
    Finding("the resolved document of an accepted study is rejected", std::string(e.what()) + "\n" + resolved.dump());
  }
  return 0;
}
