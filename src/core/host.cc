#include "scaratune/core/host.h"

#include <unistd.h>

namespace scaratune {

std::string HostName() {
  char buf[256] = {0};
  return ::gethostname(buf, sizeof(buf) - 1) == 0 ? std::string(buf) : std::string("?");
}

}  // namespace scaratune
