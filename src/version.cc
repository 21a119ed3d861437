#include "scaratune/version.h"

namespace scaratune {

const char* Version() { return SCARATUNE_VERSION; }
const char* GitRevision() { return SCARATUNE_GIT_REVISION; }

}  // namespace scaratune
