// Monte Carlo calibration of the identification's intervals (study.hpp).
#include "pneuforce/identify/study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "idim.hpp"
#include "internal.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/identify/experiment.hpp"
#include "pneuforce/plant/model.hpp"

namespace pneuforce::identify {

namespace {
using plant::ParamId;

struct Samples {
  std::vector<double> est, se, ls, ls_se, iv, iv_se;
  int covered = 0, agree = 0, iv_agree = 0;
};

// Within 2 combined standard errors of each other.
bool within_2se(double a, double a_se, double b, double b_se) { return std::abs(a - b) < 2.0 * std::hypot(a_se, b_se); }

// The mechanics-only configuration of the slide: its geometry, mass, viscous and Coulomb free
// and 30 % off, everything else fixed at the truth.
IdentifyOptions slide_configuration(const plant::Params& truth) {
  IdentifyOptions o;
  for (auto& c : o.parameters) c.free = false;
  for (const auto& row : plant::param_table()) o.parameters[static_cast<int>(row.id)].start = truth[row.id];
  o.parameters[static_cast<int>(ParamId::contact_m)].upper = truth[ParamId::stroke_m];
  const std::pair<ParamId, double> free[] = {
      {ParamId::mass_kg, 0.7}, {ParamId::viscous_nspm, 1.3}, {ParamId::coulomb_n, 0.7}};
  for (const auto& [id, factor] : free) {
    o.parameters[static_cast<int>(id)].free = true;
    o.parameters[static_cast<int>(id)].start = factor * truth[id];
  }
  o.stages = {Stage::mechanics};
  return o;
}

double mean_of(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}
double std_of(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean_of(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

// One line per pass of the seed's identification, then its estimates of the low-speed friction
// and the residuals' correlation time (the study's verbose mode, on stderr).
void print_passes(std::uint64_t seed, const IdentifyResult& r) {
  for (const StageSummary& s : r.summary.stages)
    std::fprintf(stderr, "seed %llu %s (%s): %d it, cost %.6g -> %.6g, %.2f s\n", static_cast<unsigned long long>(seed),
                 to_string(s.stage), s.method.c_str(), s.iterations, s.initial_cost, s.final_cost, s.time_s);
  for (const ParameterEstimate& e : r.estimates)
    if (e.id == ParamId::static_n || e.id == ParamId::stribeck_mps)
      std::fprintf(stderr, "seed %llu %s %.6g\n", static_cast<unsigned long long>(seed), e.name.c_str(), e.estimate);
  std::fprintf(stderr, "seed %llu correlation time %.3g, %s\n", static_cast<unsigned long long>(seed),
               r.summary.residual_correlation_samples, r.summary.ok ? "ok" : r.summary.message.c_str());
}
}  // namespace

bool StudyOptions::IsValid(std::string* error) const {
  if (seeds < 2) {
    if (error) *error = "study: seeds must be >= 2";
    return false;
  }
  if (!(duration_s >= 1.0 && duration_s <= 600.0)) {
    if (error) *error = "study: duration_s must be in [1, 600] s";
    return false;
  }
  return true;
}

namespace {

// The identification options of the study: the slide's mechanics-only configuration, or the
// default three-stage one from a far start; the switches of `so`.
IdentifyOptions study_configuration(const StudyOptions& so, const plant::Params& truth) {
  const bool mech = so.study == StudyCase::mechanics;
  IdentifyOptions options = mech ? slide_configuration(truth) : IdentifyOptions{};
  if (!mech) options.parameters[static_cast<int>(ParamId::polytropic_n)].start = 1.04;
  options.num_threads = so.num_threads;
  options.stop_fraction_of_std_error = so.stop_fraction_of_std_error;
  options.friction_grid = so.friction_grid;
  options.segment_repair = so.segment_repair;
  options.drop_force_at_rail = so.drop_force_at_rail;
  options.friction_restart = so.friction_restart;
  return options;
}

// One row per free parameter: seed, name, truth, estimate, its standard error (reported,
// model-based, robust), the interval and the correlation time of the residuals. Then one comment
// row: '#seed', and per residual class 'name:variance:correlation time:count'.
void append_seed_csv(const std::string& path, std::uint64_t seed, const IdentifyResult& r, const plant::Params& truth) {
  FILE* csv = std::fopen(path.c_str(), "a");
  if (!csv) return;
  for (std::size_t j = 0; j < r.free_ids.size(); ++j) {
    const ParameterEstimate& e = r.estimates[j];
    std::fprintf(csv, "%llu,%s,%.12g,%.12g,%.6g,%.6g,%.6g,%.12g,%.12g,%.4g\n", static_cast<unsigned long long>(seed),
                 e.name.c_str(), truth[e.id], e.estimate, e.std_error, e.std_error_model, e.std_error_robust, e.ci_low,
                 e.ci_high, r.summary.residual_correlation_samples);
  }
  std::fprintf(csv, "#%llu", static_cast<unsigned long long>(seed));
  for (const auto& rs : r.summary.residuals)
    std::fprintf(csv, ",%s:%.4g:%.4g:%d", rs.channel.c_str(), rs.variance_factor, rs.correlation_samples, rs.count);
  std::fprintf(csv, "\n");
  std::fclose(csv);
}

// One seed's estimates added to the samples of every free parameter; for the slide, with the
// linear least squares (IDIM-LS) and instrumental variables (IDIM-IV) cross-checks beside them.
void add_seed(const IdentifyResult& r, const plant::Params& truth, const std::vector<ParamId>& ids,
              const detail::IdimEstimate* ls, const detail::IdimEstimate* iv, std::vector<Samples>& samples) {
  for (std::size_t j = 0; j < ids.size(); ++j) {
    const ParameterEstimate* e = nullptr;
    for (const auto& row : r.estimates)
      if (row.id == ids[j]) e = &row;
    Samples& s = samples[j];
    s.est.push_back(e->estimate);
    s.se.push_back(e->std_error);
    s.covered += truth[ids[j]] >= e->ci_low && truth[ids[j]] <= e->ci_high ? 1 : 0;
    if (ls) {
      s.ls.push_back(ls->est[j]);
      s.ls_se.push_back(ls->se[j]);
      s.agree += within_2se(ls->est[j], ls->se[j], e->estimate, e->std_error) ? 1 : 0;
    }
    if (iv && iv->ok) {
      s.iv.push_back(iv->est[j]);
      s.iv_se.push_back(iv->se[j]);
      s.iv_agree += within_2se(iv->est[j], iv->se[j], e->estimate, e->std_error) ? 1 : 0;
    }
  }
}

// The LS columns are empty (0) where no cross-check ran (the joint study).
CoverageRow coverage_row(ParamId id, const plant::Params& truth, const Samples& s) {
  CoverageRow row;
  row.name = plant::param_info(id).name;
  row.truth = truth[id];
  row.mean_estimate = mean_of(s.est);
  row.empirical_std = std_of(s.est);
  row.mean_std_error = mean_of(s.se);
  row.ratio = row.empirical_std > 0.0 ? row.mean_std_error / row.empirical_std : 0.0;
  const double ok = static_cast<double>(s.est.size());
  row.coverage = ok > 0 ? s.covered / ok : 0.0;
  row.ls_mean_estimate = mean_of(s.ls);
  row.ls_mean_std_error = mean_of(s.ls_se);
  row.ls_empirical_std = std_of(s.ls);
  row.agreement = s.ls.empty() ? 0.0 : s.agree / ok;
  row.iv_mean_estimate = mean_of(s.iv);
  row.iv_mean_std_error = mean_of(s.iv_se);
  row.iv_empirical_std = std_of(s.iv);
  row.iv_agreement = s.iv.empty() ? 0.0 : s.iv_agree / static_cast<double>(s.iv.size());
  return row;
}

}  // namespace

StudyResult run_study(const StudyOptions& so) {
  std::string why;
  if (!so.IsValid(&why)) throw InputError(why);
  StudyResult out;
  const bool mech = so.study == StudyCase::mechanics;
  const plant::Params truth = mech ? SlideOptions::default_truth() : far_truth();
  const IdentifyOptions options = study_configuration(so, truth);
  std::vector<ParamId> ids;
  for (const auto& row : plant::param_table())
    if (options.parameters[static_cast<int>(row.id)].free) ids.push_back(row.id);
  std::vector<Samples> samples(ids.size());
  double time_s = 0.0;
  for (int i = 0; i < so.seeds; ++i) {
    const std::uint64_t seed = so.seed_list.empty() ? so.first_seed + static_cast<std::uint64_t>(i)
                                                    : so.seed_list[static_cast<std::size_t>(i)];
    std::vector<db::RigLog> logs;
    if (mech) {
      SlideOptions slide;
      slide.duration_s = so.duration_s;
      slide.seed = seed;
      logs.push_back(simulated_slide_log(slide));
    } else {
      logs = joint_study_logs(truth, so.duration_s, seed);
    }
    const auto t0 = std::chrono::steady_clock::now();
    const IdentifyResult r = identify(logs, {}, options);
    time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++out.runs;
    if (so.verbose) print_passes(seed, r);
    if (!r.summary.ok) {
      ++out.failed;
      if (out.failure_messages.size() < 600)
        out.failure_messages += "seed " + std::to_string(seed) + ": " + r.summary.message + "\n";
      continue;
    }
    if (!so.per_seed_csv.empty()) append_seed_csv(so.per_seed_csv, seed, r, truth);
    if (mech) {
      const detail::LogData log = detail::log_data_from_rig_log(logs.front(), "slide", truth, 0.01);
      const detail::IdimEstimate ls = detail::idim_ls(log, truth);
      const detail::IdimEstimate iv = detail::idim_iv(log, truth, ls);
      out.iv_failed += iv.ok ? 0 : 1;
      out.iv_iterations = std::max(out.iv_iterations, iv.iterations);
      add_seed(r, truth, ids, &ls, &iv, samples);
    } else {
      add_seed(r, truth, ids, nullptr, nullptr, samples);
    }
  }
  out.mean_time_s = out.runs ? time_s / out.runs : 0.0;
  for (std::size_t j = 0; j < ids.size(); ++j) out.rows.push_back(coverage_row(ids[j], truth, samples[j]));
  return out;
}

std::string StudyResult::markdown(const std::string& command) const {
  char buf[512];
  std::string out = "`" + command + "`: " + std::to_string(runs) + " identifications, " + std::to_string(failed) +
                    " failed, " + std::to_string(mean_time_s).substr(0, 5) + " s each\n\n";
  const bool ls = !rows.empty() && rows.front().ls_mean_std_error > 0.0;
  if (ls)
    out += "IDIM-IV: " + std::to_string(iv_failed) + " of " + std::to_string(runs - failed) +
           " seeds did not converge, at most " + std::to_string(iv_iterations) + " simulations each\n\n";
  out += "| parameter | truth | mean estimate | bias / std | empirical std | mean std error | ratio | 95 % coverage |";
  out += ls ? " LS mean | LS mean se | LS empirical std | agree (2 se) | IV mean | IV mean se | IV empirical std | "
              "IV agree (2 se) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
            : "\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    std::snprintf(buf, sizeof buf, "| %s | %.6g | %.6g | %+.2f | %.3g | %.3g | %.2f | %.0f %% |", r.name.c_str(),
                  r.truth, r.mean_estimate, r.empirical_std > 0 ? (r.mean_estimate - r.truth) / r.empirical_std : 0.0,
                  r.empirical_std, r.mean_std_error, r.ratio, 100.0 * r.coverage);
    out += buf;
    if (ls) {
      std::snprintf(buf, sizeof buf, " %.6g | %.3g | %.3g | %.0f %% | %.6g | %.3g | %.3g | %.0f %% |",
                    r.ls_mean_estimate, r.ls_mean_std_error, r.ls_empirical_std, 100.0 * r.agreement,
                    r.iv_mean_estimate, r.iv_mean_std_error, r.iv_empirical_std, 100.0 * r.iv_agreement);
      out += buf;
    }
    out += "\n";
  }
  if (!failure_messages.empty()) out += "\nFailures:\n" + failure_messages;
  return out;
}

// The accuracy test's hidden rig (identify/study.hpp).
plant::Params far_truth() {
  plant::Params t = plant::simulated_rig_params();
  for (ParamId p : {ParamId::stiffness_npm, ParamId::contact_m, ParamId::mass_kg, ParamId::coulomb_n, ParamId::static_n,
                    ParamId::stribeck_mps, ParamId::c_fill1, ParamId::c_exh2})
    t[p] *= 1.3;
  for (ParamId p : {ParamId::viscous_nspm, ParamId::c_exh1, ParamId::c_fill2}) t[p] *= 0.7;
  t[ParamId::critical_ratio] = 0.39;
  t[ParamId::polytropic_n] = 1.36;
  return t;
}

std::vector<db::RigLog> joint_study_logs(const plant::Params& truth, double duration_s, std::uint64_t seed) {
  std::vector<db::RigLog> out;
  const char* designs[3] = {"multisine", "random-steps", "chirp"};
  for (int i = 0; i < 3; ++i) {
    ExperimentOptions o;
    o.design = designs[i];
    o.duration_s = duration_s;
    o.payload_kg = i == 1 ? 3.0 : 0.0;
    o.seed = 1000 * seed + static_cast<std::uint64_t>(i);
    o.truth = truth;
    ExperimentResult r = run_experiment(o);
    if (!r.ok) throw InputError(std::string("study: experiment ") + designs[i] + " failed: " + r.failure);
    r.log.set_meta("source", std::string(designs[i]) + "-" + std::to_string(o.seed));
    out.push_back(std::move(r.log));
  }
  return out;
}

}  // namespace pneuforce::identify
