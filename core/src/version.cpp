#include "pneuforce/core/version.hpp"

namespace pneuforce {
const char* software_version() { return PNEUFORCE_VERSION; }
const char* git_commit() { return PNEUFORCE_GIT_COMMIT; }
}  // namespace pneuforce
