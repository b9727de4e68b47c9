#pragma once
// How a stage's work ended, for the caller's control flow and exit code.
#include <optional>
#include <string_view>

namespace pneuforce::workflow {

enum class Termination {
  completed,    // ran to its end (its result may still be a failure: see the stage's status)
  interrupted,  // stopped by SIGINT/SIGTERM; what was done is stored
};

const char* to_string(Termination t);
std::optional<Termination> parse_termination(std::string_view text);

}  // namespace pneuforce::workflow
