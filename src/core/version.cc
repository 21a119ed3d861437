#include "scaratune/core/version.h"

#include "scaratune_revision.h"  // generated at build time (cmake/revision.cmake)

namespace scaratune {

const char* Version() { return SCARATUNE_VERSION; }
const char* GitRevision() { return SCARATUNE_GIT_REVISION; }

}  // namespace scaratune
