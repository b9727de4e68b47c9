#pragma once
// The stored runs as JSON documents: one run's record, everything about it, its lineage, a
// comparison of several (the `runs` command's --json output and what its tables print).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pneuforce/db/store.hpp"

namespace pneuforce::workflow {

// An id or unique prefix that must name a run (InputError "run 'x': no such run in DB").
db::RunInfo require_run(db::Store& store, const std::string& id);
// Filters by kind and status given as text ("" = any); unknown ones are an InputError.
db::RunFilter run_filter(const std::string& kind, const std::string& status, const std::string& name, int limit);

nlohmann::json run_json(const db::RunInfo& run);
// The run with its tags, parameters, metrics, artifacts (names and sizes), parents, children
// and sample count.
nlohmann::json run_details_json(db::Store& store, const db::RunInfo& run);
// The details as the text `runs show` prints, one field per line.
std::string run_report(const db::RunInfo& run, const nlohmann::json& details);
nlohmann::json lineage_json(db::Store& store, const std::string& id);
nlohmann::json compare_json(db::Store& store, const std::vector<std::string>& ids, bool only_diff);
// The comparison as a table, numbers shortened for the eye ("*" marks the rows that differ).
std::string compare_report(db::Store& store, const std::vector<std::string>& ids, bool only_diff);

}  // namespace pneuforce::workflow
