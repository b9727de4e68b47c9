#include "pneuforce/reports/store_reader.hpp"

#include <algorithm>

#include "pneuforce/core/error.hpp"

namespace pneuforce::reports {

RunData load_run_data(db::Store& store, const std::string& id_or_prefix) {
  auto info = store.find_run(id_or_prefix);
  if (!info) throw InputError("run '" + id_or_prefix + "': not found in the database");
  RunData run;
  run.info = *info;
  run.parameters = store.parameters(info->id);
  run.metrics = store.metrics(info->id);
  run.artifacts = store.artifacts(info->id);
  run.parents = store.parents(info->id);
  run.samples = store.samples(info->id);
  return run;
}

std::vector<RunData> load_runs_data(db::Store& store, const std::vector<std::string>& ids) {
  std::vector<RunData> runs;
  for (const auto& id : ids) {
    RunData run = load_run_data(store, id);
    const bool seen = std::any_of(runs.begin(), runs.end(), [&](const RunData& r) { return r.info.id == run.info.id; });
    if (!seen) runs.push_back(std::move(run));
  }
  return runs;
}

}  // namespace pneuforce::reports
