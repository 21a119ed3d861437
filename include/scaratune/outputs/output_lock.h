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
  // Takes the lock without waiting, creating `dir` if `create` (a fresh
  // run); without `create` a missing `dir` is left alone and not locked (a
  // resume there fails on its journal). Throws OutputBusyError if another
  // process holds it, std::runtime_error if the lock file cannot be made.
  // The holder's note is cleared when the lock is released, so a refused
  // run leaves the folder as it found it.
  OutputLock(const std::string& dir, const std::string& command, bool create = true);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace scaratune
