// The machine a process runs on, as results and locks name it.
#pragma once

#include <string>

namespace scaratune {

// gethostname(), or "?" if the system does not say.
std::string HostName();

}  // namespace scaratune
