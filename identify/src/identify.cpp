// identify(): logs in, parameters with intervals, fits and diagnostics out.
#include "pneuforce/identify/identify.hpp"

#include <chrono>
#include <cmath>

#include "internal.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::identify {

namespace {
using detail::FreeParameter;
constexpr double kZ95 = 1.959963984540054;

// The 97.5 % quantile of Student's t with nu degrees of freedom (Cornish-Fisher expansion about
// the normal one; within 0.3 % of the exact value for nu >= 5). A cluster-robust covariance
// from G clusters is referred to t(G - 1) (Cameron & Miller 2015): with 10-20 clusters the
// normal quantile gives intervals that cover too rarely.
double t_quantile_975(double nu) {
  const double z = kZ95, z3 = z * z * z, z5 = z3 * z * z;
  return z + (z3 + z) / (4.0 * nu) + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * nu * nu);
}

std::string log_name(const db::RigLog& log, const char* role, std::size_t index) {
  if (auto source = log.meta("source")) return *source;
  return std::string(role) + " log " + std::to_string(index + 1);
}

std::vector<detail::LogData> convert(const std::vector<db::RigLog>& logs, const char* role, const IdentifyOptions& o) {
  std::vector<detail::LogData> out;
  const plant::Params base = o.start_params();
  for (std::size_t i = 0; i < logs.size(); ++i)
    out.push_back(detail::log_data_from_rig_log(logs[i], log_name(logs[i], role, i), base, o.geometry_tolerance));
  if (!o.drop_force_at_rail)
    for (auto& log : out) log.f_clipped.clear(), log.f_clipped_near.clear();
  return out;
}

ParameterEstimate fixed_row(const plant::ParamInfo& row, const ParameterConfig& c) {
  ParameterEstimate e;
  e.id = row.id;
  e.name = row.name;
  e.unit = row.unit;
  e.start = e.estimate = e.ci_low = e.ci_high = c.start;
  e.lower = c.lower;
  e.upper = c.upper;
  e.fixed = true;
  return e;
}

// The sandwich's correlations with, per parameter, the larger of the two variances: neither
// estimate alone is safe (the model-based one is too narrow under model error, the sandwich is
// noisy with few segments), and D C D stays a covariance.
Eigen::MatrixXd conservative_covariance(const detail::FitOutput& fo) {
  const Eigen::MatrixXd& model = fo.covariance_z;
  const Eigen::MatrixXd& robust = fo.sandwich_z;
  if (robust.rows() != model.rows() || fo.clusters < 2 * model.rows()) return model;
  const Eigen::VectorXd rd = robust.diagonal().cwiseMax(0.0);
  Eigen::VectorXd scale(model.rows());
  for (int i = 0; i < model.rows(); ++i) scale(i) = rd(i) > 0.0 ? std::sqrt(std::max(rd(i), model(i, i)) / rd(i)) : 0.0;
  Eigen::MatrixXd c = scale.asDiagonal() * robust * scale.asDiagonal();
  for (int i = 0; i < model.rows(); ++i)
    if (rd(i) <= 0.0) c(i, i) = model(i, i);
  return c;
}

void fill_estimates(const IdentifyOptions& o, const std::vector<FreeParameter>& free, const detail::FitOutput& fo,
                    IdentifyResult* r) {
  const int nf = static_cast<int>(free.size());
  const Eigen::MatrixXd cov_z = conservative_covariance(fo);
  const bool robust_used = fo.sandwich_z.rows() == nf && fo.clusters >= 2 * nf;
  const double q = robust_used ? t_quantile_975(std::max(5, fo.clusters - 1)) : kZ95;
  Eigen::VectorXd d(nf);
  for (int i = 0; i < nf; ++i) {
    const FreeParameter& fp = free[i];
    const plant::ParamInfo& row = plant::param_info(fp.id);
    ParameterEstimate e = fixed_row(row, o.parameters[static_cast<int>(fp.id)]);
    e.fixed = false;
    const double z = fo.z[i];
    e.estimate = fp.value(z);
    d(i) = fp.dvalue_dz(z);
    const double span = fp.z_upper - fp.z_lower;
    e.at_bound = z - fp.z_lower < 1e-6 * span || fp.z_upper - z < 1e-6 * span;
    for (const auto& name : fo.undetermined) e.undetermined |= name == row.name;
    const double sz = std::sqrt(std::max(0.0, cov_z(i, i)));
    if (!e.undetermined) {
      e.std_error = d(i) * sz;
      e.std_error_model = d(i) * std::sqrt(std::max(0.0, fo.covariance_z(i, i)));
      if (fo.sandwich_z.rows() == nf) e.std_error_robust = d(i) * std::sqrt(std::max(0.0, fo.sandwich_z(i, i)));
      // The interval is symmetric in the solver's coordinates: multiplicative for log scale.
      // ... and clipped to the bounds, outside which the model is not defined.
      e.ci_low = std::max(e.lower, fp.value(z - q * sz));
      e.ci_high = std::min(e.upper, fp.value(z + q * sz));
    } else {
      e.ci_low = -INFINITY;
      e.ci_high = INFINITY;
    }
    r->estimates.push_back(e);
    r->free_ids.push_back(fp.id);
  }
  for (const auto& row : plant::param_table()) {
    const ParameterConfig& c = o.parameters[static_cast<int>(row.id)];
    if (!c.free) r->estimates.push_back(fixed_row(row, c));
  }
  const Eigen::MatrixXd c = d.asDiagonal() * cov_z * d.asDiagonal();
  r->covariance = 0.5 * (c + c.transpose());
  r->correlation = Eigen::MatrixXd::Identity(nf, nf);
  for (int i = 0; i < nf; ++i)
    for (int j = 0; j < nf; ++j) {
      const double s = std::sqrt(r->covariance(i, i) * r->covariance(j, j));
      if (i != j) r->correlation(i, j) = s > 0.0 ? r->covariance(i, j) / s : 0.0;
    }
}
// The free runs that score the stages that ran: the whole plant when the joint stage ran, else
// the part each stage fitted.
std::vector<Simulation> simulations(const std::vector<Stage>& stages) {
  if (detail::has_stage(stages, Stage::joint)) return {Simulation::plant};
  std::vector<Simulation> out;
  if (detail::has_stage(stages, Stage::mechanics)) out.push_back(Simulation::mechanics);
  if (detail::has_stage(stages, Stage::valves)) out.push_back(Simulation::valves);
  return out;
}

std::string fit_meaning(const std::vector<Stage>& stages) {
  std::string ran;
  for (Stage st : stages) ran += (ran.empty() ? "" : ", ") + std::string(to_string(st));
  if (detail::has_stage(stages, Stage::joint))
    return "stages " + ran + ": fit % of f, p1, p2, x from a free run of the whole plant driven by the logged commands";
  std::string out = "stages " + ran + " (no joint stage): fit %";
  if (detail::has_stage(stages, Stage::mechanics))
    out += " of x and f from the motion simulated from the measured pressures (mechanics)";
  if (detail::has_stage(stages, Stage::valves))
    out += std::string(detail::has_stage(stages, Stage::mechanics) ? "; " : "") +
           " of p1 and p2 simulated from the logged commands and the measured motion (valves)";
  return out + "; the whole plant was not simulated";
}

// A free parameter that no requested stage fits cannot be determined by that stage subset.
void check_stage_coverage(const IdentifyOptions& o) {
  std::string missing;
  for (const auto& row : plant::param_table()) {
    if (!o.parameters[static_cast<int>(row.id)].free) continue;
    bool fitted = false;
    for (Stage st : o.stages) fitted |= detail::in_stage(row.id, st, o.stages);
    if (!fitted) missing += (missing.empty() ? "" : ", ") + std::string(row.name);
  }
  if (missing.empty()) return;
  std::string ran;
  for (Stage st : o.stages) ran += (ran.empty() ? "" : ", ") + std::string(to_string(st));
  throw InputError("solver.stages = \"" + ran + "\" cannot determine the free parameters " + missing +
                   " (fix them in [parameters] or add the stage that fits them: valves for the valve and "
                   "thermodynamic ones, joint for any)");
}
}  // namespace

IdentifyResult identify(const std::vector<db::RigLog>& estimation, const std::vector<db::RigLog>& validation,
                        const IdentifyOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw InputError("identify options: " + why);
  if (estimation.empty()) throw InputError("identify: no estimation log given");
  check_stage_coverage(options);
  const std::vector<detail::LogData> est = convert(estimation, "estimation", options);
  const std::vector<detail::LogData> val = convert(validation, "validation", options);
  for (const auto& log : est) detail::check_excitation(log, options.stages);

  const std::vector<FreeParameter> free = detail::free_parameters(options);
  const detail::FitOutput fo = detail::fit(est, free, options);

  IdentifyResult r;
  IdentifySummary& s = r.summary;
  s.stages = fo.stages;
  s.fit_meaning = fit_meaning(options.stages);
  s.free_parameter_count = static_cast<int>(free.size());
  r.params = options.start_params();
  if (!fo.ok) {
    s.ok = false;
    s.message = fo.message;
    for (const auto& row : plant::param_table())
      r.estimates.push_back(fixed_row(row, options.parameters[static_cast<int>(row.id)]));
    for (auto& e : r.estimates) e.fixed = !options.parameters[static_cast<int>(e.id)].free;
  } else {
    r.params = detail::params_from_z(options.start_params(), free, fo.z);
    fill_estimates(options, free, fo, &r);
    s.residuals = fo.residuals;
    s.undetermined = fo.undetermined;
    s.residual_variance = fo.residual_variance;
    s.residual_correlation_samples = fo.residual_correlation_samples;
    s.residual_count = fo.residual_count;
    for (Simulation sim : simulations(options.stages)) {
      for (const auto& log : est) s.fits.push_back(detail::free_run_fit(log, r.params, "estimation", sim));
      for (const auto& log : val) s.fits.push_back(detail::free_run_fit(log, r.params, "validation", sim));
    }
    for (std::size_t i = 0; i < s.fits.size(); ++i) {
      const std::size_t per_sim = est.size() + val.size();
      const std::size_t j = i % per_sim;
      const detail::LogData& log = j < est.size() ? est[j] : val[j - est.size()];
      for (auto& d :
           detail::residual_diagnostics(log, s.fits[i], options.diagnostic_lags, options.diagnostic_decimation_s))
        s.diagnostics.push_back(std::move(d));
    }
    s.explains = detail::explain_line(s.diagnostics);
    detail::judge_noise_level(&s);
    s.ok = true;
    std::string diverged;
    for (const auto& f : s.fits)
      if (!f.simulated_ok) diverged += (diverged.empty() ? "" : ", ") + f.name + " (" + to_string(f.simulation) + ")";
    if (!diverged.empty()) {
      s.ok = false;
      s.message = "the identified model's free-run simulation diverged on " + diverged;
    } else if (!s.undetermined.empty()) {
      std::string names;
      for (const auto& n : s.undetermined) names += (names.empty() ? "" : ", ") + n;
      s.message = "too little excitation: the data cannot determine " + names +
                  " (fix them in the configuration or add experiments that excite them)";
      s.ok = !options.fail_on_undetermined;
    }
  }
  s.table = r.estimates;
  s.correlation = r.correlation;
  s.total_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace pneuforce::identify
