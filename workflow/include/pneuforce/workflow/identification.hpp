#pragma once
// The identification result as the chain stores it: the record below is the schema of the
// identification artifact (artifact::kIdentification, JSON) that tuning (uncertainty_of_run)
// and reports read back, and store_identification writes every piece of an identification run.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "pneuforce/db/store.hpp"
#include "pneuforce/identify/identify.hpp"

namespace pneuforce::workflow {

struct ParameterRow {
  std::string name, unit;
  double start = 0.0, estimate = 0.0, std_error = 0.0;
  double ci_low = 0.0, ci_high = 0.0;  // NaN when not finite (stored as null)
  double lower = 0.0, upper = 0.0;
  bool fixed = false, at_bound = false, undetermined = false;
};

struct ChannelFitRow {
  std::string channel;
  double fit_percent = 0.0, rms = 0.0, noise_sigma = 0.0;  // NaN when not finite
};

struct LogFitRow {
  std::string log, role;
  bool simulated_ok = true;
  std::vector<ChannelFitRow> channels;
};

struct StageRow {
  std::string stage, termination;
  int iterations = 0;
  double initial_cost = 0.0, final_cost = 0.0, time_s = 0.0;
  bool converged = false;
  // Which pass of the stage (the joint stage runs several: coarse levels, state passes, all
  // segments) and how it ended: "converged", "iteration cap" or "failed" (identify::to_string).
  std::string method, status;
};

struct ResidualRow {
  std::string channel;
  double mean = 0.0, std_dev = 0.0, max_abs = 0.0, outlier_fraction = 0.0;
};

// A log measured against the identified model's free run, channel by channel (what the report
// draws). The identification stage fills these when it keeps its traces.
struct TraceChannel {
  std::string name, unit;
  std::vector<double> measured, simulated;
};
struct LogTrace {
  std::string name, run_id, role;
  std::vector<double> t;
  std::vector<TraceChannel> channels;
};

struct IdentificationRecord {
  std::string run_id;
  bool ok = false;
  std::string failure;  // why not (or warnings when ok); "message" in the JSON
  std::vector<ParameterRow> parameters;
  std::vector<LogFitRow> fits;
  std::vector<StageRow> stages;
  std::vector<ResidualRow> residuals;
  std::vector<std::string> undetermined;
  double residual_variance = 0.0, residual_correlation_samples = 1.0, total_time_s = 0.0;
  // Rows and columns named by covariance_names (SI units). Older artifacts hold a correlation
  // instead: covariance_is_correlation says so.
  std::vector<std::string> covariance_names;
  Eigen::MatrixXd covariance;
  bool covariance_is_correlation = false;
  std::vector<LogTrace> logs;
};

IdentificationRecord identification_record(const identify::IdentifyResult& result, const std::string& run_id);
std::string to_json(const IdentificationRecord& record);
// Throws InputError naming `source` for text that is not an identification record.
IdentificationRecord parse_identification(std::string_view json, const std::string& source);

// Everything an identification run stores: parameters (standard errors when determined),
// fits and residuals as metrics, the Ceres report, the configuration, the plant (when ok) and
// the record (with `logs` as traces).
void store_identification(db::Store& store, const std::string& run_id, const identify::IdentifyResult& result,
                          const identify::IdentifyOptions& options, const std::vector<LogTrace>& logs = {});
// The record of an identification run; nullopt when it has none.
std::optional<IdentificationRecord> load_identification(db::Store& store, const std::string& run_id);

}  // namespace pneuforce::workflow
