// Helpers shared by the tests: a temporary folder per test, reading and
// writing files, snapshots of a folder, and running the scaratune CLI
// (SCARATUNE_CLI, set by tests/CMakeLists) as a separate process.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace scaratune_test {

// Golden-section minimum of a unimodal f on [lo, hi] (searched in log x).
inline double GoldenMin(const std::function<double(double)>& f, double lo, double hi) {
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double a = std::log(lo), b = std::log(hi);
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = f(std::exp(c)), fd = f(std::exp(d));
  for (int i = 0; i < 200 && b - a > 1e-15; ++i) {
    if (fc < fd) {
      b = d, d = c, fd = fc, c = b - g * (b - a), fc = f(std::exp(c));
    } else {
      a = c, c = d, fc = fd, d = a + g * (b - a), fd = f(std::exp(d));
    }
  }
  return std::exp(0.5 * (a + b));
}


// Single-quoted for the shell.
inline std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// The file's bytes; "" if it cannot be opened (tests poll files that are not there yet).
inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Fields of one CSV line; a trailing separator gives a last, empty field.
inline std::vector<std::string> Split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, sep)) out.push_back(field);
  if (!line.empty() && line.back() == sep) out.push_back("");
  return out;
}

// Everything under `dir`: relative path → file contents ("<folder>" for a
// folder), to check that a command left a folder byte-for-byte as it was.
inline std::map<std::string, std::string> Snapshot(const std::string& dir) {
  namespace fs = std::filesystem;
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    files[rel] = e.is_directory() ? std::string("<folder>") : ReadText(e.path().string());
  }
  return files;
}

// A fresh folder under gtest's TempDir for each test, removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = ::testing::TempDir() + "scaratune_test_XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    ASSERT_NE(::mkdtemp(buf.data()), nullptr);
    dir_ = buf.data();
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  // Writes `text` to `name` in the folder; returns its path.
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    WriteText(path, text);
    return path;
  }

  std::string dir_;
};

// Sets an environment variable for the scope (the test's own process and the
// commands it runs); restores what was there. The suite runs with
// SCARATUNE_FIGURES=off (CMakeLists.txt); a test of the figures turns them on.
class ScopedEnvironment {
 public:
  ScopedEnvironment(const std::string& name, const std::string& value) : name_(name) {
    const char* old = std::getenv(name.c_str());
    had_ = old != nullptr;
    if (had_) old_ = old;
    ::setenv(name.c_str(), value.c_str(), 1);
  }
  ~ScopedEnvironment() {
    if (had_) {
      ::setenv(name_.c_str(), old_.c_str(), 1);
    } else {
      ::unsetenv(name_.c_str());
    }
  }
  ScopedEnvironment(const ScopedEnvironment&) = delete;
  ScopedEnvironment& operator=(const ScopedEnvironment&) = delete;

 private:
  std::string name_, old_;
  bool had_ = false;
};

struct CliResult {
  int code = -1;
  std::string out, err;
};

class CliTest : public TempDirTest {
 protected:
  // Runs the CLI with `args` (already quoted as needed) from the temporary
  // folder. Its output goes to files beside that folder, not into it.
  CliResult Run(const std::string& args) {
    const std::string out = dir_ + ".stdout", err = dir_ + ".stderr";
    const std::string cmd =
        "cd " + Quote(dir_) + " && " + Quote(SCARATUNE_CLI) + " " + args + " >" + Quote(out) + " 2>" + Quote(err);
    const int status = std::system(cmd.c_str());
    CliResult r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = ReadText(out);
    r.err = ReadText(err);
    std::filesystem::remove(out);
    std::filesystem::remove(err);
    return r;
  }
};

}  // namespace scaratune_test
