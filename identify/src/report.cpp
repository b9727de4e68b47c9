// The Ceres-style reports of an identification: one paragraph, or everything.
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>

#include "pneuforce/identify/identify.hpp"

namespace pneuforce::identify {

namespace {
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

std::string flags_of(const ParameterEstimate& e) {
  std::string f;
  if (e.fixed) f += "fixed ";
  if (e.at_bound) f += "at-bound ";
  if (e.undetermined) f += "undetermined ";
  if (!f.empty()) f.pop_back();
  return f;
}
}  // namespace

std::string IdentifySummary::BriefReport() const {
  const char* verdict = !ok ? "FAILED" : above_noise ? "CONVERGED ABOVE ITS NOISE" : "CONVERGED";
  std::string out = format("Identification %s: %d free parameters, %d residuals, %.1f s", verdict, free_parameter_count,
                           residual_count, total_time_s);
  for (const auto& st : stages)
    out += format("; %s (%s) %d it (%s), %.2f s, cost %.4g -> %.4g", to_string(st.stage), st.method.c_str(),
                  st.iterations, to_string(st.termination_type), st.time_s, st.initial_cost, st.final_cost);
  for (const auto& fit : fits)
    for (const auto& c : fit.channels)
      if (std::isfinite(c.fit_percent)) {  // the first channel that moves
        out += format("; fit %s %.1f %% (%s %s, %s)", c.channel.c_str(), c.fit_percent, fit.role.c_str(),
                      fit.name.c_str(), to_string(fit.simulation));
        break;
      }
  if (!message.empty()) out += ". " + message;
  if (above_noise) out += ". Warning: " + above_noise_line;
  if (!explains.empty()) out += ". Warning: " + explains;
  return out + "\n";
}

namespace {

// The sections of the full report, in its order.
std::string parameter_section(const IdentifySummary& s) {
  std::string out;
  out += format("%-24s %-11s %12s %12s %12s %12s %12s  %-10s %9s %9s\n", "parameter", "unit", "start", "estimate",
                "std error", "95% low", "95% high", "flags", "se model", "se robust");
  for (const auto& e : s.table)
    out += format("%-24s %-11s %12.5g %12.5g %12.3g %12.5g %12.5g  %-10s %9.3g %9.3g\n", e.name.c_str(), e.unit.c_str(),
                  e.start, e.estimate, e.std_error, e.ci_low, e.ci_high, flags_of(e).c_str(), e.std_error_model,
                  e.std_error_robust);
  return out;
}

std::string fit_section(const IdentifySummary& s) {
  std::string out;
  out += "\nFit % = 100*(1 - |y - yhat|/|y - mean y|) of a free run (- : the channel does not move)\n";
  if (!s.fit_meaning.empty()) out += s.fit_meaning + "\n";
  out += format("%-10s %-28s %-10s %9s %9s %9s %9s\n", "role", "log", "simulation", "f", "p1", "p2", "x");
  for (const auto& fit : s.fits) {
    out += format("%-10s %-28s %-10s", fit.role.c_str(), fit.name.c_str(), to_string(fit.simulation));
    for (const char* name : {"f", "p1", "p2", "x"}) {
      const ChannelFit* found = nullptr;
      for (const auto& c : fit.channels)
        if (c.channel == name) found = &c;
      out += !found                              ? format(" %9s", "")
             : std::isfinite(found->fit_percent) ? format(" %9.2f", found->fit_percent)
                                                 : format(" %9s", "-");
    }
    out += fit.simulated_ok ? "\n" : "  (diverged)\n";
  }
  out += "\nNoise sigma estimated per log (f N, p1 Pa, p2 Pa, x m):\n";
  for (const auto& fit : s.fits) {
    out += format("  %-28s", fit.name.c_str());
    for (const auto& c : fit.channels) out += format(" %10.3g", c.noise_sigma);
    out += "\n";
  }
  return out;
}

std::string residual_section(const IdentifySummary& s) {
  std::string out;
  out += format(
      "\nResiduals in noise sigmas at the estimate (the covariance's problem); pooled variance factor %.4g, "
      "largest correlation time %.1f samples. Each channel is weighted by its own pair.\n",
      s.residual_variance, s.residual_correlation_samples);
  out += format("%-18s %9s %10s %10s %10s %12s %10s %10s\n", "channel", "count", "mean", "std", "max |r|", "|r| > 5",
                "variance", "corr time");
  for (const auto& r : s.residuals)
    out += format("%-18s %9d %10.3f %10.3f %10.2f %11.3f%% %10.4g %10.1f\n", r.channel.c_str(), r.count, r.mean,
                  r.std_dev, r.max_abs, 100.0 * r.outlier_fraction, r.variance_factor, r.correlation_samples);
  out += s.above_noise ? s.above_noise_line + "\n"
         : s.worst_variance_channel.empty()
             ? "Residual variance against the noise not judged (no joint stage: the inputs' noise is in it).\n"
             : format("Largest residual variance %.2f noise variances (%s), within the limit %.1f.\n",
                      s.worst_variance_factor, s.worst_variance_channel.c_str(), kAboveNoiseFactor);
  return out;
}

std::string diagnostics_section(const IdentifySummary& s) {
  std::string out;
  if (!s.diagnostics.empty()) {
    out +=
        "\nDoes the model explain the data (free-run residuals, 1 sample per lag; 99 % band; Ljung-Box at 99 %; "
        "cross-correlation with the input leading)\n";
    out += format("%-28s %-4s %6s %7s %7s %9s %6s %10s %10s %-4s %7s %6s  %s\n", "log", "ch", "lag ms", "count", "band",
                  "worst r", "at", "beyond", "Q / limit", "in", "cross", "at", "verdict");
    for (const auto& d : s.diagnostics)
      out += format("%-28s %-4s %6.0f %7d %7.3f %9.3f %6d %7d/%-2d %5.0f/%-4.0f %-4s %7.3f %6d  %s\n", d.log.c_str(),
                    d.channel.c_str(), 1e3 * d.lag_s, d.count, d.band, d.worst_autocorrelation, d.worst_lag,
                    d.lags_beyond_band, d.lags, d.ljung_box_q, d.ljung_box_limit, d.worst_input.c_str(), d.worst_cross,
                    d.worst_cross_lag,
                    d.quantization_limited      ? "not judged (quantization step > noise)"
                    : d.white && d.uncorrelated ? "explained"
                    : !d.white                  ? "coloured"
                                                : "input-correlated");
    out += s.explains.empty() ? "Every channel's residual is white and uncorrelated with the inputs.\n"
                              : s.explains + "\n";
    if (s.above_noise) out += s.above_noise_line + "\n";
  }
  return out;
}

std::string determination_section(const IdentifySummary& s) {
  std::string out;
  if (!s.undetermined.empty()) {
    out += "\nNot determined by the data (rank-deficient Jacobian):";
    for (const auto& n : s.undetermined) out += " " + n;
    out += "\n";
  }
  if (s.correlation.rows() > 0) {
    out += "\nCorrelation of the free parameters\n";
    std::vector<const ParameterEstimate*> free_rows;
    for (const auto& e : s.table)
      if (!e.fixed) free_rows.push_back(&e);
    for (std::size_t i = 0; i < free_rows.size() && i < static_cast<std::size_t>(s.correlation.rows()); ++i) {
      out += format("%-16.16s", free_rows[i]->name.c_str());
      for (std::size_t j = 0; j <= i; ++j) out += format(" %5.2f", s.correlation(i, j));
      out += "\n";
    }
  }
  return out;
}

std::string stage_section(const IdentifySummary& s) {
  std::string out;
  for (const auto& st : s.stages) {
    out += format("\n---- stage %s (%s): %s, %d iterations, %s (%.2f s)\n", to_string(st.stage), st.method.c_str(),
                  to_string(st.termination_type), st.iterations, st.termination.c_str(), st.time_s);
    out += st.full_report;
  }
  return out;
}

}  // namespace

std::string IdentifySummary::FullReport() const {
  return BriefReport() + "\n" + parameter_section(*this) + fit_section(*this) + residual_section(*this) +
         diagnostics_section(*this) + determination_section(*this) + stage_section(*this);
}

}  // namespace pneuforce::identify
