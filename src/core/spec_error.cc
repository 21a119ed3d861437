#include "scaratune/core/spec_error.h"

#include <cstdio>

namespace scaratune {

namespace {

// Control characters shown as JSON escapes, so that a report stays on one line.
std::string Printable(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", static_cast<unsigned>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

SpecError::SpecError(const std::string& file, const std::string& pointer, const std::string& message)
    : std::runtime_error(Printable(file + ": " + (pointer.empty() ? std::string("") : pointer + ": ") + message)),
      file_(file),
      pointer_(pointer) {}

}  // namespace scaratune
