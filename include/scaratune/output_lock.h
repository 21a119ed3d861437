// One study at a time per output folder: tune, pareto and robustness hold an
// advisory lock (flock) on DIR/.scaratune.lock for the whole run, so a
// requeued job or a second start cannot interleave with a running one. The
// kernel drops the lock when the holder dies, so a killed run never leaves
// the folder locked. The file says who holds it ("<host> <pid> <command>").
#pragma once

#include <stdexcept>
#include <string>

namespace scaratune {

// The folder is held by another process; what() names it (host and pid).
class OutputBusyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class OutputLock {
 public:
  // Creates `dir` if needed and takes the lock without waiting. Throws
  // OutputBusyError if another process holds it, std::runtime_error if the
  // lock file cannot be made.
  OutputLock(const std::string& dir, const std::string& command);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace scaratune
