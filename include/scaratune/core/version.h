// The library's version and the git revision it was built from. Only
// src/core/version.cc sees them (CMakeLists.txt), so a new commit recompiles one small file.
#pragma once

namespace scaratune {

const char* Version();      // e.g. "0.2.0"
const char* GitRevision();  // short hash, or "unknown" outside a git checkout

}  // namespace scaratune
