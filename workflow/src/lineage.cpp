#include "pneuforce/workflow/lineage.hpp"

namespace pneuforce::workflow {

namespace {
constexpr LineageRole kRoles[] = {LineageRole::estimation, LineageRole::validation, LineageRole::plant,
                                  LineageRole::controller};
}

const char* to_string(LineageRole role) {
  switch (role) {
    case LineageRole::estimation:
      return "estimation";
    case LineageRole::validation:
      return "validation";
    case LineageRole::plant:
      return "plant";
    case LineageRole::controller:
      return "controller";
  }
  return "?";
}

std::optional<LineageRole> parse_lineage_role(std::string_view text) {
  for (const LineageRole r : kRoles)
    if (text == to_string(r)) return r;
  return std::nullopt;
}

void add_parents(db::Store& store, const std::string& child_id, const std::vector<Parent>& parents) {
  if (parents.empty()) return;
  std::vector<db::LineageRecord> records;
  for (const auto& p : parents) records.push_back({p.run_id, to_string(p.role)});
  store.add_lineage(child_id, records);
}

std::vector<std::string> parents_in_role(db::Store& store, const std::string& run_id, LineageRole role) {
  std::vector<std::string> out;
  for (const auto& p : store.parents(run_id))
    if (p.role == to_string(role)) out.push_back(p.parent_id);
  return out;
}

}  // namespace pneuforce::workflow
