#include "scaratune/outputs/output_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "scaratune/core/files.h"
#include "scaratune/core/host.h"

namespace scaratune {

namespace {

std::string ReadHolder(int fd) {
  char buf[512] = {0};
  const ssize_t n = ::pread(fd, buf, sizeof(buf) - 1, 0);
  std::string holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
  return holder;
}

}  // namespace

OutputLock::OutputLock(const std::string& dir, const std::string& command, bool create) {
  if (!create && ::access(dir.c_str(), F_OK) != 0) return;
  EnsureDirectory(dir);
  const std::string path = dir + "/.scaratune.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const std::string holder = ReadHolder(fd_);
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK) {
      std::string host, pid, what;
      const std::size_t a = holder.find(' '), b = a == std::string::npos ? a : holder.find(' ', a + 1);
      if (b != std::string::npos) {
        host = holder.substr(0, a);
        pid = holder.substr(a + 1, b - a - 1);
        what = holder.substr(b + 1);
      }
      throw OutputBusyError(dir + " is in use by another study (" +
                            (pid.empty() ? std::string("holder unknown")
                                         : "scaratune " + what + ", pid " + pid + " on " + host) +
                            "); wait for it to end, or choose another --out");
    }
    throw std::runtime_error("cannot lock " + path + ": " + std::strerror(err));
  }
  const std::string holder = HostName() + " " + std::to_string(::getpid()) + " " + command + "\n";
  // Best effort: the lock holds without the note; a second run's message then lacks the holder.
  const bool noted = ::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, holder.data(), holder.size(), 0) >= 0;
  static_cast<void>(noted);
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  const bool cleared = ::ftruncate(fd_, 0) == 0;  // the note goes with the holder
  static_cast<void>(cleared);
  ::close(fd_);  // closing drops the flock
}

}  // namespace scaratune
