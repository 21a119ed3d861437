// The error of a study input: the file, the JSON pointer of the field and what
// was wrong with it. Every reader throws it; the CLI prints it and exits 2.
#pragma once

#include <stdexcept>
#include <string>

namespace scaratune {

// what() is "<file>: <pointer>: <message>" (no pointer part for a whole-file
// error), with control characters shown as JSON escapes so it stays one line.
class SpecError : public std::runtime_error {
 public:
  SpecError(const std::string& file, const std::string& pointer, const std::string& message);
  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }

 private:
  std::string file_;
  std::string pointer_;
};

}  // namespace scaratune
