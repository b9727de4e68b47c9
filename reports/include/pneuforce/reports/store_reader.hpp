#pragma once
// Reads what a report needs of a run from the run database.
#include <string>
#include <vector>

#include "pneuforce/db/store.hpp"
#include "pneuforce/reports/report.hpp"

namespace pneuforce::reports {

// One run by id or unique id prefix; InputError "run 'X': not found" when there is none.
RunData load_run_data(db::Store& store, const std::string& id_or_prefix);
// Several, in the order given; a run named twice is read once.
std::vector<RunData> load_runs_data(db::Store& store, const std::vector<std::string>& ids);

}  // namespace pneuforce::reports
