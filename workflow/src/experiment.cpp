#include "pneuforce/workflow/experiment.hpp"

#include <nlohmann/json.hpp>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/plant/simulated_rig.hpp"
#include "pneuforce/workflow/run_scope.hpp"

namespace pneuforce::workflow {

namespace {
nlohmann::json config_json(const ExperimentRequest& q) {
  const identify::ExperimentOptions& o = q.options;
  nlohmann::json truth = nlohmann::json::object();
  for (const auto& row : plant::param_table()) truth[std::string(row.name)] = o.truth[row.id];
  return {{"rig", q.rig},
          {"design", o.design},
          {"description", identify::describe_design(o.design)},
          {"duration_s", o.duration_s},
          {"payload_kg", o.payload_kg},
          {"seed", o.seed},
          {"noise_scale", o.noise_scale},
          {"outlier_fraction", o.outlier_fraction},
          {"mismatch", plant::to_string(o.mismatch)},  // physics the model lacks (docs/identification.md)
          {"truth_file", q.truth_path},
          {"truth", truth}};  // rig: "sim" or "sim:NAME"
}
}  // namespace

plant::Params parse_sim_rig(const std::string& rig, const std::string& option) {
  std::string names;
  for (const auto& n : plant::sim_rig_names()) names += (names.empty() ? "" : ", ") + ("sim:" + n);
  if (rig == "sim") return plant::simulated_rig_params();
  if (rig.rfind("sim:", 0) == 0)
    if (auto p = plant::sim_rig_params(rig.substr(4))) return *p;
  throw InputError(option + ": '" + rig + "' is not a simulated rig (expected sim or one of " + names + ")");
}

ExperimentOutcome run_experiment(db::Store& store, const ExperimentRequest& q, std::FILE* progress) {
  if (q.rig != "sim" && q.rig.rfind("sim:", 0) != 0)
    throw InputError("--rig: '" + q.rig +
                     "' is not a rig this command drives (expected sim or sim:NAME; logs from a real rig come in with "
                     "`pneuforce import`)");
  parse_sim_rig(q.rig, "--rig");  // refuses an unknown name with the list
  const identify::ExperimentOptions& o = q.options;
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  db::NewRun nr;
  nr.kind = db::RunKind::experiment;
  nr.name = "experiment " + o.design + (o.payload_kg > 0.0 ? " p" + std::to_string(o.payload_kg).substr(0, 4) : "");
  nr.config_json = config_json(q).dump();
  nr.seed = static_cast<std::int64_t>(o.seed);
  nr.notes = identify::describe_design(o.design);
  RunScope scope(store, nr);
  if (progress)
    std::fprintf(progress, "experiment: run %s: %s, %.1f s, payload %.2f kg, seed %llu\n", scope.id().c_str(),
                 o.design.c_str(), o.duration_s, o.payload_kg, static_cast<unsigned long long>(o.seed));
  ExperimentOutcome out{scope.id(), {}};
  scope.guard([&] {
    out.result = identify::run_experiment(o);
    out.result.log.set_meta("run_id", scope.id());
    store.add_samples(scope.id(), out.result.log);
    std::vector<db::ParameterRecord> truth;
    for (const auto& row : plant::param_table())
      truth.push_back(
          {std::string(row.name), o.truth[row.id], row.lower, row.upper, std::nullopt, true, std::string(row.unit)});
    store.add_parameters(scope.id(), truth);
    // The truth as a plant file too, readable by identify/tune/simulate as it is.
    store.add_artifact(scope.id(), {"truth.toml", "application/toml", plant::params_to_toml(o.truth)});
    if (!q.out_csv.empty()) db::write_rig_log(out.result.log, q.out_csv);
  });
  scope.finish(out.result.ok ? db::RunStatus::finished : db::RunStatus::failed, out.result.failure);
  return out;
}

}  // namespace pneuforce::workflow
