#include "pneuforce/workflow/termination.hpp"

namespace pneuforce::workflow {

const char* to_string(Termination t) {
  switch (t) {
    case Termination::completed:
      return "completed";
    case Termination::interrupted:
      return "interrupted";
  }
  return "?";
}

std::optional<Termination> parse_termination(std::string_view text) {
  for (const Termination t : {Termination::completed, Termination::interrupted})
    if (text == to_string(t)) return t;
  return std::nullopt;
}

}  // namespace pneuforce::workflow
