#include "pneuforce/workflow/identify.hpp"

#include <filesystem>
#include <fstream>
#include <optional>

#include <nlohmann/json.hpp>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/log_profile.hpp"
#include "pneuforce/identify/config.hpp"
#include "pneuforce/workflow/identification.hpp"
#include "pneuforce/workflow/lineage.hpp"
#include "pneuforce/workflow/run_scope.hpp"

namespace pneuforce::workflow {

db::RigLog load_log(db::Store& store, const std::string& what, std::string* run_id) {
  run_id->clear();
  if (std::filesystem::exists(what)) {
    db::RigLog log = db::read_rig_log(what);
    log.set_meta("source", what);
    return log;
  }
  const auto run = store.find_run(what);
  if (!run) throw InputError("'" + what + "': neither a rig log file nor a run in " + store.path());
  if (run->kind != db::RunKind::experiment)
    throw InputError("'" + what + "': run " + run->id + " is a " + db::to_string(run->kind) +
                     " run, expected an experiment");
  *run_id = run->id;
  db::RigLog log = store.samples(run->id);
  log.set_meta("source", run->id);
  return log;
}

namespace {
db::NewRun new_run(const IdentifyRequest& q) {
  const nlohmann::json inputs = {{"estimation", q.estimation}, {"validation", q.validation}};
  db::NewRun nr;
  nr.kind = db::RunKind::identification;
  nr.name = "identify " + std::to_string(q.estimation.size()) + " log(s)";
  nr.config_json =
      nlohmann::json{
          {"inputs", inputs}, {"config_file", q.config_path}, {"config", identify::identify_config_to_toml(q.options)}}
          .dump();
  return nr;
}

// Each log's measured and free-run simulated channels at full resolution (what the report draws
// and decimates), from the fits the identification kept.
std::vector<LogTrace> traces_of(const identify::IdentifyResult& result, const std::vector<std::string>& run_ids) {
  std::vector<LogTrace> logs;
  for (std::size_t i = 0; i < result.summary.fits.size(); ++i) {
    const identify::LogFit& fit = result.summary.fits[i];
    if (fit.traces.empty()) continue;
    LogTrace trace{fit.name, i < run_ids.size() ? run_ids[i] : "", fit.role, fit.t, {}};
    for (const auto& c : fit.traces) {
      const char* unit = c.channel == "f" ? "N" : c.channel == "x" ? "m" : "Pa";
      trace.channels.push_back({c.channel, unit, c.measured, c.simulated});
    }
    logs.push_back(std::move(trace));
  }
  return logs;
}

std::vector<db::RigLog> load_logs(db::Store& store, const std::vector<std::string>& whats, LineageRole role,
                                  std::vector<Parent>* parents, std::vector<std::string>* run_ids,
                                  const db::LogProfile* profile) {
  std::vector<db::RigLog> logs;
  for (const auto& what : whats) {
    if (profile && std::filesystem::exists(what)) {  // a file through the profile: one log per segment
      for (auto& log : db::read_rig_log(what, *profile)) {
        log.set_meta("source", what);
        logs.push_back(std::move(log));
        run_ids->push_back("");
      }
      continue;
    }
    std::string run_id;
    logs.push_back(load_log(store, what, &run_id));
    run_ids->push_back(run_id);  // "" for a file
    if (!run_id.empty()) parents->push_back({run_id, role});
  }
  return logs;
}
}  // namespace

IdentifyOutcome run_identification(db::Store& store, const IdentifyRequest& q, std::FILE* progress) {
  RunScope scope(store, new_run(q));
  IdentifyOutcome out{scope.id(), {}};
  scope.guard([&] {
    std::vector<Parent> parents;
    std::vector<std::string> run_ids;  // per log, estimation then validation, as the fits are
    const auto profile =
        q.profile_path.empty() ? std::optional<db::LogProfile>{} : db::load_log_profile(q.profile_path);
    const db::LogProfile* p = profile ? &*profile : nullptr;
    const auto est = load_logs(store, q.estimation, LineageRole::estimation, &parents, &run_ids, p);
    const auto val = load_logs(store, q.validation, LineageRole::validation, &parents, &run_ids, p);
    add_parents(store, scope.id(), parents);
    if (progress)
      std::fprintf(progress, "identify: run %s, %zu estimation and %zu validation log(s)\n", scope.id().c_str(),
                   est.size(), val.size());
    out.result = identify::identify(est, val, q.options);
    store_identification(store, scope.id(), out.result, q.options, traces_of(out.result, run_ids));
    if (out.result.summary.ok && !q.out_path.empty()) {
      std::ofstream file(q.out_path);
      file << "# identified by pneuforce identify, run " << scope.id() << "\n"
           << plant::params_to_toml(out.result.params);
      if (!file) {
        scope.fail("cannot write " + q.out_path);
        throw InputError(q.out_path + ": cannot write the parameter file");
      }
    }
  });
  scope.finish(out.result.summary.ok ? db::RunStatus::finished : db::RunStatus::failed, out.result.summary.message);
  return out;
}

}  // namespace pneuforce::workflow
