#pragma once
// Grey-box output-error identification of the plant of plant-model.md from rig logs (the
// nlgreyest idea: named parameters with units, start values, bounds and a fixed flag; several
// experiments at once; fit % per channel; covariance), fitted with Ceres by automatic
// differentiation through plant::Model<ceres::Jet>.
//
// The fit runs in stages over segments of every log (multiple shooting: each segment's initial
// state is a parameter block, tied to the end of the previous segment by continuity residuals):
//   mechanics  x and f from the motion equation driven by the measured p1, p2;
//   valves     p1 and p2 from the pressure equations driven by the logged commands and the
//              motion found by the mechanics stage;
//   joint      the whole model driven by the commands only, every free parameter at once.
// Channels are weighted by the noise estimated from each log, not by their units.
#include <array>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pneuforce/db/rig_log.hpp"
#include "pneuforce/plant/params.hpp"

namespace pneuforce::identify {

// How the solver sees a parameter: log scale for positive quantities spanning decades
// (conductances, stiffness, mass), linear (divided by a typical magnitude) otherwise.
enum class Scale { linear, log };
enum class Stage { mechanics, valves, joint };
enum class Loss { none, huber, cauchy };
// How a stage's solver ended: converged on its own test (Ceres' tolerances, or the statistical
// stopping rule: the last step moved no parameter by more than stop_fraction_of_std_error of
// its standard error), stopped by its iteration cap, or failed.
enum class Termination { converged, iteration_cap, failed };
// What a free run simulates (the fit % and traces of a log): the whole plant from the commands
// (when the joint stage ran), the motion from the measured pressures (mechanics), or the
// pressures from the commands and the measured motion (valves).
enum class Simulation { plant, mechanics, valves };
const char* to_string(Stage stage);
const char* to_string(Termination termination);
const char* to_string(Simulation simulation);
const char* to_string(Scale scale);
const char* to_string(Loss loss);

struct ParameterConfig {
  bool free = false;
  double start = 0.0;  // also the value used when fixed
  double lower = 0.0, upper = 0.0;
  Scale scale = Scale::linear;
};

// Progress of the solver, one event per Ceres iteration (for stderr).
struct ProgressEvent {
  Stage stage = Stage::joint;
  int iteration = 0;
  double cost = 0.0;
  double step_norm = 0.0;  // |dz| in the solver's scaled coordinates
  double elapsed_s = 0.0;  // since identify() started
};

struct IdentifyOptions {
  // Every parameter of plant::ParamId: free or fixed, start, bounds, scale. The defaults free
  // the spec's "identified by default" set with the spec's bounds, starting at the reference rig.
  std::array<ParameterConfig, plant::kParamCount> parameters = default_parameters();
  std::vector<Stage> stages{Stage::mechanics, Stage::valves, Stage::joint};
  int max_iterations = 50;  // per stage
  double function_tolerance = 1e-8;
  // The statistical stopping rule (the joint stage): it also stops when an accepted step moved no parameter
  // by more than this fraction of its (model-based) standard error: further iterations change
  // the estimate by less than its uncertainty can resolve. 0 switches the rule off.
  double stop_fraction_of_std_error = 0.1;
  // Speed of the default three-stage fit (docs/identification.md, "Speed"). With a joint stage
  // following: the valves stage as equation error (the pressure equations on the measured,
  // Savitzky-Golay smoothed pressures and their slopes; no simulation) instead of output error;
  // a grid over static_n x stribeck_mps (the joint cost in double) as the joint stage's start;
  // the joint stage first on every coarse_segment_stride-th segment (each on its own), then on
  // all of them (1: off).
  bool valves_equation_error = true;
  bool friction_grid = false;
  // Multiple shooting's own local minima (docs/identification.md, "The default three-stage fit:
  // Monte Carlo"): after each joint level, a segment whose residuals' mean square exceeds 4
  // noise variances restarts from the previous segment's simulated end (or, first in its log,
  // from the measurements), the level is solved again and kept when its cost ends lower.
  bool segment_repair = true;
  // Force samples on a rail of the sensor (the channel's extreme value held for 3 or more
  // samples: clipped) get no residual: they say only that the force was at least that large.
  bool drop_force_at_rail = true;
  // The joint stage's other minima of the low-speed friction (docs/identification.md): when
  // its residuals stay coloured (correlation time > 1.5 samples), the full level is solved again
  // with static_n x stribeck_mps moved from the estimate (from their start values when either
  // is at a bound) to x1.04, x0.8 and x0.96, x1.25, and when neither ends lower to x1.0039,
  // x0.978 and back, the rest and the segment states kept; the lowest cost is kept, repeated
  // while a move ends lower and the residuals stay coloured (3 rounds at most; one round of the
  // large moves when the correlation time is 3 or less). A large move that ends white is
  // followed by the small moves from there. Runs only on coloured residuals.
  bool friction_restart = true;
  int coarse_segment_stride = 4;
  // Before the joint stage's full problem: its segment states alone, the parameters held
  // (Jets of 4 instead of 20).
  bool joint_state_pass = true;
  double segment_s = 0.25;          // multiple-shooting segment length
  double continuity_weight = 10.0;  // continuity residual weight, in 1/sigma of the state
  Loss loss = Loss::none;           // robust loss for logs with outliers
  double loss_scale = 3.0;          // in noise standard deviations
  int num_threads = 2;
  // The model is integrated by the plant's production integrator (the Rosenbrock method),
  // adaptive with its local error tolerances multiplied by integrator_tolerance_scale: tighter
  // than the rig's own (1.0), whose local errors near v = 0 bias static_n and stribeck_mps.
  // integrator_fixed_step_s > 0 uses fixed steps of that length instead (a cost that is smooth
  // in the parameters; no better on the simulated rig, see docs/identification.md).
  double integrator_fixed_step_s = 0.0;
  double integrator_tolerance_scale = 0.3;
  // Covariance: singular values below this (relative to the largest) count as not determined.
  double min_reciprocal_condition_number = 1e-12;
  // A log whose metadata bore_m / rod_m / stroke_m differ from the parameters by more than this
  // (relative) is from another rig and is refused.
  double geometry_tolerance = 0.01;
  // Free parameters the data cannot determine make identify() report failure (else a warning).
  bool fail_on_undetermined = true;
  // Residual diagnostics of the free runs (nlgreyest's resid): autocorrelation and
  // input-residual cross-correlation up to diagnostic_lags lags of the residuals taken every
  // diagnostic_decimation_s (docs/identification.md, "Does the model explain the data").
  int diagnostic_lags = 25;
  double diagnostic_decimation_s = 0.02;
  std::function<void(const ProgressEvent&)> progress;  // optional

  static std::array<ParameterConfig, plant::kParamCount> default_parameters();
  plant::Params start_params() const;
  int free_count() const;
  bool IsValid(std::string* error) const;
};

// The most parameters that can be free at once (the solver's parameter block is fixed-size so
// that the autodiff Jets have a compile-time dimension).
inline constexpr int kMaxFreeParameters = 16;

struct ParameterEstimate {
  plant::ParamId id{};
  std::string name, unit;
  double start = 0.0, estimate = 0.0;
  double lower = 0.0, upper = 0.0;  // bounds
  double std_error = 0.0;           // 0 when fixed or undetermined
  // The two estimates it is the larger of: the model-based one (sigma^2 H^-1 scaled by the
  // residuals' correlation time; for the joint stage each channel by its own residual variance
  // and correlation time, in the sandwich form of the estimator the solver ran), and the
  // cluster-robust sandwich (clusters of consecutive segments, about 2 s).
  double std_error_model = 0.0, std_error_robust = 0.0;
  double ci_low = 0.0, ci_high = 0.0;  // 95 % interval (estimate when fixed)
  bool fixed = true, at_bound = false, undetermined = false;
};

// Fit of one channel of one log: 100*(1 - |y - yhat|/|y - mean y|).
struct ChannelFit {
  std::string channel;  // f, p1, p2, x
  double fit_percent = 0.0;
  double rms = 0.0;          // of y - yhat, in the channel's unit
  double noise_sigma = 0.0;  // estimated from the log
};

// One channel of a free run at full resolution: what was measured, what the identified model
// simulated, and the difference (measured - simulated), all in the channel's SI unit.
struct ChannelTrace {
  std::string channel;  // f, p1, p2, x (N, Pa, Pa, m)
  std::vector<double> measured, simulated, residual;
};

struct LogFit {
  std::string name;                           // from the log's metadata (design/run) or index
  std::string role;                           // "estimation" or "validation"
  Simulation simulation = Simulation::plant;  // what was simulated: which channels, from what
  std::vector<ChannelFit> channels;           // plant: f, p1, p2, x; mechanics: f, x; valves: p1, p2
  bool simulated_ok = true;                   // the free run stayed finite and inside the stroke
  std::vector<double> t;                      // s, the log's time column
  std::vector<ChannelTrace> traces;           // one per entry of `channels`, same order
};

struct StageSummary {
  Stage stage{};
  // "equation error" (mechanics: the filtered force balance; valves before a joint stage: the
  // pressure equations on the smoothed pressures) or "output error" (simulated channels).
  // Without a joint stage the mechanics stage runs both, in that order. The joint stage runs
  // as several entries: "output error, first 1/16 of each log", "..., segment states only, ..."
  // (the state pass), ..., and last "output error" (all segments).
  std::string method;
  int iterations = 0;
  double initial_cost = 0.0, final_cost = 0.0;
  double time_s = 0.0;
  bool converged = false;  // termination_type == converged
  Termination termination_type = Termination::failed;
  std::string termination;  // Ceres' message (or the statistical rule's)
  std::string full_report;  // ceres::Solver::Summary::FullReport()
};

struct ResidualStats {
  std::string channel;  // stage/channel: mechanics f, mechanics motion, valves p1, joint x ...
  double mean = 0.0, std_dev = 0.0, max_abs = 0.0;  // of the normalised residual (in sigmas)
  double outlier_fraction = 0.0;                    // |r| > 5 sigma
  // This channel's own scale of the covariance: its residual variance (in noise sigmas^2, dof
  // corrected) and integrated autocorrelation time (samples, Sokal's window). 0 variance: the
  // channel's residuals are exactly 0 (a constant channel the model matches): no information.
  double variance_factor = 0.0, correlation_samples = 1.0;
  int count = 0;
};

// Whiteness and input-residual cross-correlation of one channel's free-run residual (measured -
// simulated) on one log, at one sample every `decimation` (lags in those samples). Under the
// hypothesis that the model explains the data, the residual is white (sensor noise) and both
// normalised correlations are within +-band = 2.58/sqrt(count) at 99 %; Ljung-Box's Q over `lags`
// is then chi-square with `lags` degrees of freedom.
struct ResidualDiagnostic {
  std::string log, channel;                 // channel: f, p1, p2, x
  int decimation = 1, lags = 0, count = 0;  // count: decimated samples
  double lag_s = 0.0;                       // one lag in seconds
  double band = 0.0;                        // 2.58 / sqrt(count)
  double worst_autocorrelation = 0.0;       // the largest |r(k)|, k = 1..lags, signed
  int worst_lag = 0;
  int lags_beyond_band = 0;
  double ljung_box_q = 0.0, ljung_box_limit = 0.0;  // limit: chi-square(lags) 99 % quantile
  // Cross-correlation with the inputs at lags 0..lags (input leading: under feedback the
  // residual drives later inputs, so negative lags say nothing about the model).
  std::string worst_input;  // u1, u2 (plant, valves) or p1, p2 (mechanics)
  double worst_cross = 0.0;
  int worst_cross_lag = 0;
  bool white = true;         // Q <= limit
  bool uncorrelated = true;  // |worst_cross| <= band
  // Not tested: the channel's converter step exceeds its white noise (a position encoder finer
  // than its step is rare): its quantization error follows the signal, coloured whatever the
  // model. `white` and `uncorrelated` stay true; the statistics are still computed.
  bool quantization_limited = false;
  double quantization_step = 0.0;  // in the channel's unit, 0 when not quantized
};

// Residual variance over estimated noise variance beyond which a converged fit is flagged as
// ending above its noise (IdentifySummary::above_noise). Good fits of the study's experiments
// reach 1.16 (docs/identification.md, "A fit that ends above its noise"); the fit stuck in the
// second friction minimum 2.77.
inline constexpr double kAboveNoiseFactor = 2.0;
// Correlation time (samples) of a joint channel's residuals beyond which a converged fit is
// flagged the same way whatever its variance: white residuals give 1.0-1.13 on the study's fits
// in the main minimum; seed 82 in a near friction minimum ended at 8.27 with a variance of 1.92
// noise variances (below kAboveNoiseFactor), the second friction minimum at 11-13.
inline constexpr double kColouredResidualSamples = 3.0;

struct IdentifySummary {
  bool ok = false;
  std::string message;  // why not, one line (or warnings when ok)
  std::vector<StageSummary> stages;
  std::vector<LogFit> fits;  // estimation logs then validation logs (free run)
  // The residuals the covariance is computed from (the joint stage's, or those of the stages
  // that ran when there is no joint stage), per stage and channel.
  std::vector<ResidualStats> residuals;
  // The free runs' residual diagnostics, one per log and channel of `fits`; `explains` is empty
  // when every one passes, else one line naming the worst channel, log and lag ("the model does
  // not explain f on multisine-11: residual autocorrelation 0.62 at lag 120 ms, beyond the
  // 99 % band +-0.058").
  std::vector<ResidualDiagnostic> diagnostics;
  std::string explains;
  bool model_explains_data() const { return explains.empty(); }
  // The fit's level against its noise: a fit stuck in a local minimum converges like any other
  // but leaves residuals several times its noise. The joint stage's channel whose residual
  // variance over its estimated noise variance (ResidualStats::variance_factor) is the largest
  // (none without a joint stage: there the measured inputs' noise is in the residual);
  // `above_noise` when that exceeds kAboveNoiseFactor, or when a joint channel's residuals stay
  // correlated over more than kColouredResidualSamples, with one line naming the channel and the
  // figure (also in BriefReport and the diagnostics of FullReport).
  std::string worst_variance_channel;
  double worst_variance_factor = 0.0;
  bool above_noise = false;
  std::string above_noise_line;
  std::vector<std::string> undetermined;  // parameter names the data cannot determine
  // Pooled over the channels: cost*2/(m - n), and the largest integrated autocorrelation time
  // (samples). The covariance weights each channel by its own pair (ResidualStats): m
  // correlated residuals carry the information of about m / tau independent ones.
  double residual_variance = 0.0;
  double residual_correlation_samples = 1.0;
  // What ran and what its fit means, one sentence (e.g. "mechanics only: fit % of x and f
  // simulated from the measured pressures").
  std::string fit_meaning;
  int residual_count = 0, free_parameter_count = 0;
  double total_time_s = 0.0;
  // Copies for the reports: the parameter table and the correlation of the free parameters.
  std::vector<ParameterEstimate> table;
  Eigen::MatrixXd correlation;

  std::string BriefReport() const;
  std::string FullReport() const;
};

struct IdentifyResult {
  plant::Params params;                      // every parameter, identified or fixed
  std::vector<ParameterEstimate> estimates;  // every free parameter first, then the fixed ones
  std::vector<plant::ParamId> free_ids;      // order of the rows and columns below
  Eigen::MatrixXd covariance;                // of the free parameters, in their SI units
  Eigen::MatrixXd correlation;
  IdentifySummary summary;
};

// Fits the plant to the estimation logs and scores the result on every log (the validation
// logs by a free-run simulation driven by their commands). Bad input (a log missing metadata
// or channels, another geometry, options that are not valid, too little excitation) throws
// InputError; a diverging simulation or a solver failure returns summary.ok = false with the
// reason in summary.message.
IdentifyResult identify(const std::vector<db::RigLog>& estimation, const std::vector<db::RigLog>& validation,
                        const IdentifyOptions& options);

}  // namespace pneuforce::identify
