// Does the model explain the data: the residual tests of nlgreyest's resid on the free runs.
// The residual of a free run is measured - simulated. With the right model and white sensor
// noise it is that noise: white, and uncorrelated with the inputs that drove the simulation. A
// missing physical effect shows as a coloured residual (slow, structured) or one that follows
// an input. The tests run on one sample every diagnostic_decimation_s (20 ms): the sensors'
// noise is white at any decimation, while a correct model's free run is not exactly white at
// 1 kHz: the mechanics free run is driven by the measured (noisy) pressures, whose noise the
// contact resonance (about 20 Hz, decaying in about 30 ms) turns into a coloured force; at
// 10 ms that colour failed the spec rig's 4 s chirp (Q 49 > 44), at 20 ms it passes (Q 31, 16)
// while a LuGre rig fails by far (Q 283, 146). 25 lags of 20 ms reach the 500 ms a mechanical
// or thermal effect needs to show.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "internal.hpp"

namespace pneuforce::identify::detail {

namespace {
constexpr double kBand99 = 2.576;  // two-sided 99 % quantile of the standard normal

// Decimated, mean-removed copy of y (non-finite samples end the series: a free run that left
// the data has no residual after that point).
std::vector<double> decimated(const std::vector<double>& y, int step) {
  std::vector<double> out;
  for (std::size_t k = 0; k < y.size(); k += static_cast<std::size_t>(step)) {
    if (!std::isfinite(y[k])) break;
    out.push_back(y[k]);
  }
  double mean = 0.0;
  for (double v : out) mean += v;
  if (!out.empty()) mean /= static_cast<double>(out.size());
  for (double& v : out) v -= mean;
  return out;
}

double sum_squares(const std::vector<double>& y, std::size_t n) {
  double s = 0.0;
  for (std::size_t k = 0; k < n; ++k) s += y[k] * y[k];
  return s;
}

// Normalised correlation sum_k a[k+lag] b[k] / sqrt(sum a^2 sum b^2) over the first n samples.
double correlation(const std::vector<double>& a, const std::vector<double>& b, std::size_t n, int lag) {
  const double denom = std::sqrt(sum_squares(a, n) * sum_squares(b, n));
  if (!(denom > 0.0)) return 0.0;
  double s = 0.0;
  for (std::size_t k = 0; k + static_cast<std::size_t>(lag) < n; ++k) s += a[k + static_cast<std::size_t>(lag)] * b[k];
  return s / denom;
}

// Wilson-Hilferty: the chi-square quantile with `dof` degrees of freedom at the normal quantile z
// (within 0.1 % of the exact one for dof >= 10 at 99 %).
double chi_square_quantile(int dof, double z) {
  const double k = static_cast<double>(dof);
  const double c = 1.0 - 2.0 / (9.0 * k) + z * std::sqrt(2.0 / (9.0 * k));
  return k * c * c * c;
}

// The converter step seen in a channel: the smallest positive difference between its distinct
// values (0 for a channel that is not quantized, or shows fewer than 8 distinct values).
double quantization_step(std::vector<double> y) {
  std::sort(y.begin(), y.end());
  y.erase(std::unique(y.begin(), y.end()), y.end());
  if (y.size() < 8) return 0.0;
  double step = y[1] - y[0];
  for (std::size_t i = 2; i < y.size(); ++i) step = std::min(step, y[i] - y[i - 1]);
  // Unquantized data has differences many orders of magnitude below its spread.
  return step > 1e-9 * (y.back() - y.front()) ? step : 0.0;
}

double channel_sigma(const LogData& log, const std::string& channel) {
  if (channel == "f") return log.sigma.f;
  if (channel == "p1") return log.sigma.p1;
  if (channel == "p2") return log.sigma.p2;
  return log.sigma.x;
}

std::string format_ms(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f ms", 1e3 * s);
  return buf;
}
}  // namespace

std::vector<ResidualDiagnostic> residual_diagnostics(const LogData& log, const LogFit& fit, int lags,
                                                     double decimation_s) {
  std::vector<ResidualDiagnostic> out;
  if (!fit.simulated_ok) return out;
  const int step = std::max(1, static_cast<int>(std::lround(decimation_s / log.period_s)));
  // The inputs the free run was driven by: the commands, or the measured pressures (mechanics).
  const bool mechanics = fit.simulation == Simulation::mechanics;
  const char* input_names[2] = {mechanics ? "p1" : "u1", mechanics ? "p2" : "u2"};
  const std::vector<double> inputs[2] = {decimated(mechanics ? log.p1 : log.u1, step),
                                         decimated(mechanics ? log.p2 : log.u2, step)};
  for (const ChannelTrace& trace : fit.traces) {
    const std::vector<double> e = decimated(trace.residual, step);
    const std::size_t n = e.size();
    if (n < static_cast<std::size_t>(4 * lags) || !(sum_squares(e, n) > 0.0)) continue;
    ResidualDiagnostic d;
    d.log = fit.name;
    d.channel = trace.channel;
    d.decimation = step;
    d.lags = lags;
    d.count = static_cast<int>(n);
    d.lag_s = step * log.period_s;
    d.band = kBand99 / std::sqrt(static_cast<double>(n));
    const double nn = static_cast<double>(n);
    for (int k = 1; k <= lags; ++k) {
      const double r = correlation(e, e, n, k);
      d.ljung_box_q += nn * (nn + 2.0) * r * r / (nn - k);
      d.lags_beyond_band += std::abs(r) > d.band ? 1 : 0;
      if (std::abs(r) > std::abs(d.worst_autocorrelation)) d.worst_autocorrelation = r, d.worst_lag = k;
    }
    d.ljung_box_limit = chi_square_quantile(lags, 2.326);  // one-sided 99 %
    d.white = d.ljung_box_q <= d.ljung_box_limit;
    // Input leading the residual. Under the hypothesis (white residual) each normalised
    // cross-correlation has variance 1/n whatever the input's own colour (Bartlett), so the same
    // band holds; the largest of 2 (lags + 1) values is compared with it.
    for (int i = 0; i < 2; ++i) {
      const std::size_t m = std::min(n, inputs[i].size());
      if (m < n || !(sum_squares(inputs[i], m) > 0.0)) continue;  // a constant input explains nothing
      for (int k = 0; k <= lags; ++k) {
        const double r = correlation(e, inputs[i], n, k);
        if (std::abs(r) > std::abs(d.worst_cross))
          d.worst_cross = r, d.worst_cross_lag = k, d.worst_input = input_names[i];
      }
    }
    d.uncorrelated = std::abs(d.worst_cross) <= d.band;
    // Widrow: quantization error is white and independent of the signal when the step is below
    // about one noise sigma; beyond, it is a function of the signal (coloured), so the test
    // would reject a correct model. Such a channel is reported, not judged.
    d.quantization_step = quantization_step(trace.measured);
    if (d.quantization_step > channel_sigma(log, trace.channel)) {
      d.quantization_limited = true;
      d.white = d.uncorrelated = true;
    }
    out.push_back(d);
  }
  return out;
}

std::string explain_line(const std::vector<ResidualDiagnostic>& diagnostics) {
  // The worst: the largest excess of Ljung-Box's Q over its limit, else of a cross-correlation
  // over the band.
  const ResidualDiagnostic* worst = nullptr;
  double worst_excess = 1.0;
  bool worst_is_white = true;
  for (const auto& d : diagnostics) {
    const double excess = !d.white ? d.ljung_box_q / d.ljung_box_limit : std::abs(d.worst_cross) / d.band;
    if (d.white && d.uncorrelated) continue;
    // A coloured residual outranks a correlated one (it is the primary test).
    if (!worst || (!d.white && worst_is_white) || ((!d.white) == (!worst_is_white) && excess > worst_excess)) {
      worst = &d, worst_excess = excess, worst_is_white = d.white;
    }
  }
  if (!worst) return "";
  char buf[320];
  if (!worst->white)
    std::snprintf(buf, sizeof buf,
                  "the model does not explain %s on %s: residual autocorrelation %.2f at lag %s, beyond the 99 %% "
                  "band +-%.3f (Ljung-Box Q %.0f > %.1f over %d lags of %s)",
                  worst->channel.c_str(), worst->log.c_str(), worst->worst_autocorrelation,
                  format_ms(worst->worst_lag * worst->lag_s).c_str(), worst->band, worst->ljung_box_q,
                  worst->ljung_box_limit, worst->lags, format_ms(worst->lag_s).c_str());
  else
    std::snprintf(buf, sizeof buf,
                  "the model does not explain %s on %s: residual correlated with %s (%.2f with the input leading by "
                  "%s), beyond the 99 %% band +-%.3f",
                  worst->channel.c_str(), worst->log.c_str(), worst->worst_input.c_str(), worst->worst_cross,
                  format_ms(worst->worst_cross_lag * worst->lag_s).c_str(), worst->band);
  return buf;
}

void judge_noise_level(IdentifySummary* s) {
  // Only the joint stage's channels: there the model is driven by the commands, which carry no
  // noise, so a right model leaves the sensors' noise (0.26-1.16 of its estimate on good fits).
  // The mechanics and valves stages alone are driven by measured signals whose noise the
  // simulation integrates (a good slide fit: x residual 317 encoder noise variances), and
  // continuity is a constraint, not a measurement.
  const ResidualStats* coloured = nullptr;  // the joint channel correlated over the most samples
  for (const ResidualStats& r : s->residuals) {
    if (r.channel.rfind("joint ", 0) != 0) continue;
    if (r.variance_factor > s->worst_variance_factor)
      s->worst_variance_factor = r.variance_factor, s->worst_variance_channel = r.channel;
    if (r.correlation_samples > kColouredResidualSamples &&
        (coloured == nullptr || r.correlation_samples > coloured->correlation_samples))
      coloured = &r;
  }
  s->above_noise = s->worst_variance_factor > kAboveNoiseFactor || coloured != nullptr;
  if (!s->above_noise) return;
  char buf[320];
  if (s->worst_variance_factor > kAboveNoiseFactor)
    std::snprintf(buf, sizeof buf,
                  "the fit ends above its noise: %s residual variance %.2f times its noise variance (limit %.1f; a "
                  "local minimum, or a model that does not explain the data)",
                  s->worst_variance_channel.c_str(), s->worst_variance_factor, kAboveNoiseFactor);
  else
    std::snprintf(buf, sizeof buf,
                  "the fit ends above its noise: %s residuals correlated over %.1f samples (limit %.1f, white: 1; "
                  "variance %.2f times the noise's; a local minimum, or a model that does not explain the data)",
                  coloured->channel.c_str(), coloured->correlation_samples, kColouredResidualSamples,
                  coloured->variance_factor);
  s->above_noise_line = buf;
}

}  // namespace pneuforce::identify::detail
