#pragma once
// Runs of every kind built in memory, shaped like what the stages store (docs/reports.md).
#include <map>
#include <string>
#include <vector>

#include "pneuforce/reports/report.hpp"

namespace pneuforce::reports::testing {

// A closed-loop run on a sine reference at 1 kHz with SMFC internals (with_gains) or without
// (a PI run): columns t,u1,u2,p1,p2,x,f,f_ref and the controller's f_filt,df,idf,s,c1,...
RunData make_closed_loop_run(const std::string& id, db::RunKind kind, std::size_t rows, bool with_gains,
                             double error_scale);
RunData make_identification_run(const std::string& id, std::size_t rows_per_log);
RunData make_tuning_run(const std::string& id, std::size_t evaluations);
// Stores a fixture run the way the stages do (kind, name, records, samples, lineage, finished);
// returns the id the store gave it.
std::string store_run(db::Store& store, const RunData& run, const std::vector<db::LineageRecord>& parents = {});
// Metrics per scenario as the simulate/deploy stages store them, scaled by `scale`.
std::vector<db::MetricRecord> scenario_metrics(double scale);
// A deployment of the SMFC on one scenario as `pneuforce deploy` stores it: tuned in
// `tuning_id` (its parent, role "controller") or the built-in hand-set default when empty;
// metrics of that scenario only (iae_ns = 10*scale, rmse_n = rmse_pct = 2*scale).
RunData make_deployment_run(const std::string& id, const std::string& scenario, const std::string& tuning_id,
                            double scale, std::size_t rows);
// The demo's chain: identification id0001, tuning tu0001, the tuned SMFC (error scale 0.5, or
// tuned_scale[case]) and the hand-set default (1.0) on the six reference cases and `held_out`.
std::vector<RunData> make_chain(const std::map<std::string, double>& tuned_scale, const std::vector<std::string>& held_out,
                                double held_out_tuned_scale, std::size_t rows);
// An SMFC controller TOML with the given breakpoints for every system.
std::string smfc_toml(double b1, double b2, double gain_max);

}  // namespace pneuforce::reports::testing
