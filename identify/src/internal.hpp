#pragma once
// What the identification's translation units share: a log as the fit sees it, the mapping
// between the solver's scaled coordinates and the parameters, and the fit's input and output.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pneuforce/db/rig_log.hpp"
#include "pneuforce/identify/identify.hpp"
#include "pneuforce/plant/params.hpp"

namespace pneuforce::identify::detail {

struct NoiseSigma {
  double f = 1.0, p1 = 1.0, p2 = 1.0, x = 1.0;
};

struct LogData {
  std::string name;
  double period_s = 1e-3;
  plant::Params params;  // the fixed values with this log's payload and supply
  std::vector<double> t, u1, u2, p1, p2, x, f;
  // Position smoothed by a local quadratic fit (Savitzky-Golay, +-10 ms) and its first two
  // derivatives: the regressors of the mechanics stage and the start of the segment states.
  std::vector<double> x_smooth, v_smooth, a_smooth;
  NoiseSigma sigma;
  std::size_t rows() const { return t.size(); }
};

// Standard deviation of the white part of a signal from its second differences
// (var(y[k+1] - 2 y[k] + y[k-1]) = 6 sigma^2 for white noise), robust to outliers (MAD); floored
// by the quantization step seen in the data over sqrt(12), so that a flat quantized channel still
// has a weight.
double estimate_noise_sigma(const std::vector<double>& y);

// Converts a rig log; refuses (InputError naming the log and key) a log without the required
// metadata or channels, or one whose geometry differs from `base`.
LogData log_data_from_rig_log(const db::RigLog& log, const std::string& name, const plant::Params& base,
                              double geometry_tolerance);

// Local quadratic least-squares fit over +-half_width samples: value, slope and curvature per
// sample (the windows are shifted inward at the ends).
void savitzky_golay(const std::vector<double>& y, double period_s, int half_width, std::vector<double>* value,
                    std::vector<double>* first, std::vector<double>* second);

// Refuses a log that does not move the plant enough to identify anything (InputError).
void check_excitation(const LogData& log);

// One free parameter: value = start * exp(z) (log) or start + scale * z (linear).
struct FreeParameter {
  plant::ParamId id{};
  Scale kind = Scale::linear;
  double start = 0.0, scale = 1.0;
  double z_lower = 0.0, z_upper = 0.0;
  double value(double z) const;
  double dvalue_dz(double z) const;
};
std::vector<FreeParameter> free_parameters(const IdentifyOptions& options);

// The identification's groups: the mechanics stage frees the mechanical parameters, the valves
// stage the valve and thermodynamic ones, the joint stage everything.
bool in_stage(plant::ParamId id, Stage stage);

struct FitOutput {
  bool ok = false;
  std::string message;
  std::vector<double> z;                  // one per free parameter
  Eigen::MatrixXd covariance_z;           // sigma^2 H^-1, scaled by the correlation time
  Eigen::MatrixXd sandwich_z;             // cluster-robust, one cluster per segment
  int clusters = 0;
  std::vector<std::string> undetermined;
  std::vector<StageSummary> stages;
  std::vector<ResidualStats> residuals;
  double residual_variance = 0.0;
  double residual_correlation_samples = 1.0;
  int residual_count = 0;
};

// The staged multiple-shooting fit with Ceres (fit.cpp: the one translation unit with autodiff).
FitOutput fit(const std::vector<LogData>& logs, const std::vector<FreeParameter>& free,
              const IdentifyOptions& options);

plant::Params params_from_z(const plant::Params& base, const std::vector<FreeParameter>& free,
                            const std::vector<double>& z);

// Free run of the model driven by the log's commands from its first samples (validation).
LogFit free_run_fit(const LogData& log, const plant::Params& model_params, const std::string& role);

}  // namespace pneuforce::identify::detail
