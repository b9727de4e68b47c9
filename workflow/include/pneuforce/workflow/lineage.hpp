#pragma once
// The roles a parent run plays for its child in the lineage table.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pneuforce/db/store.hpp"

namespace pneuforce::workflow {

enum class LineageRole {
  estimation,  // an experiment an identification fitted
  validation,  // an experiment an identification only simulated (free-run fit)
  plant,       // the identification a tuning ran on
  controller,  // the tuning whose controller a deployment ran
};

const char* to_string(LineageRole role);
std::optional<LineageRole> parse_lineage_role(std::string_view text);

struct Parent {
  std::string run_id;
  LineageRole role;
};

void add_parents(db::Store& store, const std::string& child_id, const std::vector<Parent>& parents);
// The parents of a run in one role, in the order they were added.
std::vector<std::string> parents_in_role(db::Store& store, const std::string& run_id, LineageRole role);

}  // namespace pneuforce::workflow
