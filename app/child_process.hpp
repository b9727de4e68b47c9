#pragma once
// Runs this very binary as a child with other arguments, capturing its stdout. The demo chains
// the stages through the same commands a user runs, so that what it shows is what they get.
#include <string>
#include <vector>

namespace pneuforce::app {

struct ChildResult {
  int exit_code = -1;  // the child's exit status, or 128 + signal
  std::string out;     // everything it wrote on stdout
};

// argv[0] is this executable (/proc/self/exe); the child's stderr is ours.
ChildResult run_self(const std::vector<std::string>& args);

}  // namespace pneuforce::app
