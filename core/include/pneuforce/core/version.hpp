#pragma once
#include <string>

namespace pneuforce {
// Software version and the git commit it was built from; stored with every run.
const char* software_version();
const char* git_commit();
}  // namespace pneuforce
