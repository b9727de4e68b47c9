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
  // The mechanics stage's regressors, "parallel filtered" (IDIM practice): one Gaussian kernel g
  // applied to every signal of the force balance, so that x*g'' and x*g' are exactly the second
  // and first derivative of the filtered position and the linear terms of the balance hold
  // between the filtered signals as they do between the raw ones (filtering only the position
  // would attenuate the acceleration and not the drive: a biased mass). Valid on samples
  // [filter_half_width, rows - filter_half_width).
  std::vector<double> xf, vf, af, p1f, p2f, ff;
  std::vector<double> filter_kernel;  // g itself (2 half_width + 1 taps): the friction is filtered in the fit
  int filter_half_width = 0;
  double filter_sigma_samples = 0.0;  // g's standard deviation
  NoiseSigma sigma;
  // Force samples at the sensor's rail (clipped_at_rail): they say only that the force was at
  // least that large, so the fit gives them no residual (empty: none). `f_clipped_near` also
  // marks the samples within the filter's half width of one (the filtered force is off there).
  std::vector<char> f_clipped, f_clipped_near;
  bool f_at_rail(int k) const { return !f_clipped.empty() && f_clipped[static_cast<std::size_t>(k)]; }
  bool f_near_rail(int k) const { return !f_clipped_near.empty() && f_clipped_near[static_cast<std::size_t>(k)]; }
  std::size_t rows() const { return t.size(); }
};

// Standard deviation of the white part of a signal from its second differences
// (var(y[k+1] - 2 y[k] + y[k-1]) = 6 sigma^2 for white noise), robust to outliers (MAD); floored
// by the quantization step seen in the data over sqrt(12), so that a flat quantized channel still
// has a weight.
double estimate_noise_sigma(const std::vector<double>& y);

// The samples of a channel that sit on a rail of its sensor: the channel's largest (or smallest)
// value, when the channel reaches it for 3 or more consecutive samples and is not constant. A
// noisy signal visits its extreme code once or twice; a clipped one stays there. Empty when
// there are none.
std::vector<char> clipped_at_rail(const std::vector<double>& y);

// Converts a rig log; refuses (InputError naming the log and key) a log without the required
// metadata or channels, or one whose geometry differs from `base`.
LogData log_data_from_rig_log(const db::RigLog& log, const std::string& name, const plant::Params& base,
                              double geometry_tolerance);

// Local quadratic least-squares fit over +-half_width samples: value, slope and curvature per
// sample (the windows are shifted inward at the ends).
void savitzky_golay(const std::vector<double>& y, double period_s, int half_width, std::vector<double>* value,
                    std::vector<double>* first, std::vector<double>* second);

// Convolution with a sampled Gaussian of standard deviation sigma_samples (truncated at 4 sigma,
// normalised) or its first or second time derivative (order 1, 2); the `half_width` samples at
// each end are left at 0.
void gaussian_filter(const std::vector<double>& y, double period_s, double sigma_samples, int order,
                     std::vector<double>* out, int* half_width, std::vector<double>* kernel_out = nullptr);

// Refuses a log whose channels for the given stages do not move (InputError naming the stage):
// mechanics needs x (or f) to move, valves p1 or p2 and the commands, joint any channel and the
// commands. Constant valve commands are fine for the mechanics alone.
void check_excitation(const LogData& log, const std::vector<Stage>& stages);
bool has_stage(const std::vector<Stage>& stages, Stage stage);

// One free parameter: value = start * exp(z) (log) or start + scale * z (linear).
struct FreeParameter {
  plant::ParamId id{};
  Scale kind = Scale::linear;
  double start = 0.0, scale = 1.0;
  double z_lower = 0.0, z_upper = 0.0;
  double value(double z) const;
  double dvalue_dz(double z) const;
  double z_of(double value) const;  // the inverse of value(), unclamped
};
std::vector<FreeParameter> free_parameters(const IdentifyOptions& options);

// The identification's groups: the mechanics stage frees the mechanical parameters, the valves
// stage the valve and thermodynamic ones, the joint stage everything; the low-speed friction
// belongs to the mechanics stage only when no joint stage follows (`stages`: those that run).
bool in_stage(plant::ParamId id, Stage stage, const std::vector<Stage>& stages);

struct FitOutput {
  bool ok = false;
  std::string message;
  std::vector<double> z;  // one per free parameter
  // Model-based: sigma^2 H^-1 scaled by the correlation time, or (joint stage) the sandwich of
  // the per-channel residual variances and correlation times (covariance.cpp, channel_sandwich)
  Eigen::MatrixXd covariance_z;
  Eigen::MatrixXd sandwich_z;  // cluster-robust, one cluster per segment
  int clusters = 0;
  std::vector<std::string> undetermined;
  std::vector<StageSummary> stages;
  std::vector<ResidualStats> residuals;
  double residual_variance = 0.0;
  double residual_correlation_samples = 1.0;
  int residual_count = 0;
};

// The staged multiple-shooting fit with Ceres (fit.cpp: the one translation unit with autodiff).
FitOutput fit(const std::vector<LogData>& logs, const std::vector<FreeParameter>& free, const IdentifyOptions& options);

plant::Params params_from_z(const plant::Params& base, const std::vector<FreeParameter>& free,
                            const std::vector<double>& z);

// Free run of the model from the log's first samples (nlgreyest's compare), with traces:
// `simulation` plant: the whole plant from the commands; mechanics: x, v and the contact force
// from the measured pressures; valves: p1, p2 from the commands and the measured (smoothed) motion.
LogFit free_run_fit(const LogData& log, const plant::Params& model_params, const std::string& role,
                    Simulation simulation);

// The valves' free run (fit.cpp, which holds the valve simulation): p1, p2 over the whole log;
// false when it diverged (the rest NaN).
bool valves_free_run(const LogData& log, const plant::Params& params, std::vector<double>* p1, std::vector<double>* p2);

// The whiteness and cross-correlation tests of a free run's residuals (diagnostics.cpp), one per
// channel of `fit`; none when the free run diverged.
std::vector<ResidualDiagnostic> residual_diagnostics(const LogData& log, const LogFit& fit, int lags,
                                                     double decimation_s);
// Empty when every diagnostic passes, else the one line for the worst failing one.
std::string explain_line(const std::vector<ResidualDiagnostic>& diagnostics);

// Fills summary's worst_variance_* and above_noise* from its residuals (diagnostics.cpp).
void judge_noise_level(IdentifySummary* summary);

}  // namespace pneuforce::identify::detail
