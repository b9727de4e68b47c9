#include "pneuforce/workflow/simulate.hpp"

#include <filesystem>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "pneuforce/controller/factory.hpp"
#include "pneuforce/controller/pi.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/core/file.hpp"
#include "pneuforce/db/stop_signal.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/sim/scenario.hpp"
#include "pneuforce/workflow/artifacts.hpp"
#include "pneuforce/workflow/run_scope.hpp"
#include "pneuforce/workflow/sources.hpp"
#include "trace_log.hpp"

namespace pneuforce::workflow {

std::string config_json(const SimulateRequest& o) {
  nlohmann::ordered_json c;
  c["mode"] = o.controller.empty() ? "open-loop" : "closed-loop";
  if (!o.controller.empty()) c["controller"] = o.controller;
  if (!o.input_csv.empty()) c["input"] = o.input_csv;
  if (!o.scenarios.empty()) c["scenarios"] = o.scenarios;
  if (!o.reference_csv.empty()) c["reference"] = o.reference_csv;
  if (!o.params_path.empty()) c["params"] = o.params_path;
  if (o.payload_kg >= 0.0) c["payload_kg"] = o.payload_kg;
  if (o.f0_n >= 0.0) c["f0_n"] = o.f0_n;
  if (o.kp >= 0.0) c["kp"] = o.kp;
  if (o.ki >= 0.0) c["ki"] = o.ki;
  c["ideal"] = o.ideal;
  c["seed"] = o.seed;
  return c.dump();
}

namespace {

// The simulation's run, opened right before the first episode once the inputs are good.
class Record {
 public:
  Record(const SimulateRequest& q, const std::string& controller_file) : q_(q), controller_file_(controller_file) {}

  void begin() {
    if (q_.db_path.empty()) return;
    store_ = db::Store::open(q_.db_path);
    db::NewRun run;
    run.kind = db::RunKind::simulation;
    run.name = q_.controller.empty() ? "open-loop" : std::filesystem::path(q_.controller).stem().string();
    run.config_json = config_json(q_);
    run.seed = static_cast<std::int64_t>(q_.seed);
    scope_.emplace(*store_, run);
    if (!controller_file_.empty())
      store_->add_artifact(id(), {artifact::kController, artifact::kToml, read_file(controller_file_)});
    if (!q_.params_path.empty())
      store_->add_artifact(id(), {artifact::kPlant, artifact::kToml, read_file(q_.params_path)});
    db::install_stop_handlers();
  }
  std::string id() const { return scope_ ? scope_->id() : ""; }

  void episode(const std::string& scenario, const sim::EpisodeResult& r) {
    if (!scope_) return;
    std::vector<db::MetricRecord> metrics;
    for (const auto& [key, value] : r.metrics.items()) metrics.push_back({scenario, key, value});
    store_->add_metrics(id(), metrics);
    if (!r.ok) failures_ += (failures_.empty() ? "" : "; ") + scenario + ": " + r.failure;
  }
  // True when SIGINT/SIGTERM came: the run is then aborted.
  bool stopped() {
    if (!db::stop_requested()) return false;
    if (scope_ && !scope_->done()) scope_->finish(db::RunStatus::aborted, db::stop_reason());
    return true;
  }
  void samples(const db::RigLog& log) {
    if (scope_) store_->add_samples(id(), log);
  }
  void finish() {
    if (scope_ && !scope_->done())
      scope_->finish(failures_.empty() ? db::RunStatus::finished : db::RunStatus::failed, failures_);
  }
  void fail(const std::string& why) {
    if (scope_) scope_->fail(why);
  }

 private:
  const SimulateRequest& q_;
  std::string controller_file_;
  std::unique_ptr<db::Store> store_;
  std::optional<RunScope> scope_;
  std::string failures_;
};

std::vector<sim::Scenario> selected_scenarios(const SimulateRequest& o) {
  std::vector<sim::Scenario> out;
  if (!o.reference_csv.empty())
    out.push_back(sim::scenario_from_csv(o.reference_csv, o.f0_n >= 0.0 ? o.f0_n : 0.0,
                                         o.payload_kg >= 0.0 ? o.payload_kg : 0.0));
  try {
    for (auto& s : sim::scenarios_by_name(o.scenarios)) out.push_back(s);
  } catch (const InputError& e) {
    throw InputError(std::string("--scenario: ") + e.what());
  }
  for (auto& s : out)
    if (o.payload_kg >= 0.0) s.payload_kg = o.payload_kg;
  return out;
}

std::unique_ptr<controller::Controller> build_controller(const SimulateRequest& o, const ControllerSource& source) {
  if (o.kp >= 0.0 || o.ki >= 0.0) {
    if (o.controller != "pi") throw InputError("--kp/--ki: only with --controller pi");
    controller::PiConfig config;
    if (o.kp >= 0.0) config.kp = o.kp;
    if (o.ki >= 0.0) config.ki = o.ki;
    return std::make_unique<controller::PiController>(config);
  }
  return controller::make_controller(source.config);
}

void simulate(const SimulateRequest& o, Record& record, SimulateOutcome& out, std::FILE* progress) {
  plant::Params truth = plant::simulated_rig_params();
  if (!o.params_path.empty()) truth = plant::load_params_toml(o.params_path, truth);
  sim::EpisodeOptions options;
  options.rig.ideal = o.ideal;
  options.rig.seed = o.seed;
  std::vector<sim::Scenario> scenarios;
  if (out.closed_loop) {
    scenarios = selected_scenarios(o);
    if (scenarios.empty())
      throw InputError("simulate: --controller needs --scenario NAME (or all) or --reference FILE.csv");
    if (!o.out_csv.empty() && scenarios.size() != 1) throw InputError("--out: needs exactly one scenario");
    // One episode's trace is the run's samples; several scenarios store their metrics only.
    options.record = scenarios.size() == 1 && (!o.out_csv.empty() || !o.db_path.empty());
    const auto prototype = build_controller(o, resolve_controller(o.controller, nullptr, "--controller"));
    out.controller_kind = prototype->kind();
    record.begin();
    for (const auto& s : scenarios) {
      if (progress) std::fprintf(progress, "simulate: %s with %s\n", s.name.c_str(), out.controller_kind.c_str());
      auto c = prototype->clone();
      out.results.emplace_back(s.name, sim::run_closed_loop(truth, *c, s, options, o.f0_n));
      record.episode(s.name, out.results.back().second);
      if (record.stopped()) return void(out.termination = Termination::interrupted);
    }
  } else {
    if (!o.scenarios.empty() || !o.reference_csv.empty())
      throw InputError("--input: open loop takes no --scenario or --reference");
    if (o.payload_kg >= 0.0) truth[plant::ParamId::payload_kg] = o.payload_kg;
    const auto input = sim::open_loop_input_from_csv(o.input_csv);
    options.record = !o.out_csv.empty() || !o.db_path.empty();
    record.begin();
    out.results.emplace_back("open-loop", sim::run_open_loop(truth, input, options, o.f0_n >= 0.0 ? o.f0_n : 50.0));
    record.episode("open-loop", out.results.back().second);
    if (record.stopped()) return void(out.termination = Termination::interrupted);
  }
  if (options.record) {
    plant::Params logged = truth;
    if (out.closed_loop) logged[plant::ParamId::payload_kg] = scenarios.front().payload_kg;
    auto log = trace_to_rig_log(out.results.front().second.trace, logged, options.rig.period_s,
                                o.ideal ? "reference-sim-ideal" : "reference-sim", out.closed_loop, out.closed_loop);
    log.set_meta("seed", std::to_string(o.seed));
    if (out.closed_loop) {
      log.set_meta("controller", out.controller_kind);
      log.set_meta("scenario", out.results.front().first);
    }
    record.samples(log);
    if (!o.out_csv.empty()) {
      db::write_rig_log(log, o.out_csv);
      out.rows_written = log.rows();
    }
  }
  record.finish();
}

}  // namespace

SimulateOutcome run_simulation(const SimulateRequest& o, std::FILE* progress) {
  if (o.input_csv.empty() == o.controller.empty())
    throw InputError(
        "simulate: give exactly one of --input FILE.csv (open loop) or --controller NAME|FILE.toml (closed loop)");
  SimulateOutcome out;
  out.closed_loop = !o.controller.empty();
  std::error_code ec;
  const bool controller_file = out.closed_loop && std::filesystem::is_regular_file(o.controller, ec);
  Record record(o, controller_file ? o.controller : "");
  try {
    simulate(o, record, out, progress);
  } catch (const std::exception& e) {
    record.fail(e.what());
    throw;
  }
  out.run_id = record.id();
  return out;
}

}  // namespace pneuforce::workflow
