// Rig logs as the fit sees them: channels, per-log payload and supply, noise levels.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>

#include "internal.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::identify::detail {

using plant::ParamId;

namespace {
double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double std_dev(const std::vector<double>& y) {
  if (y.size() < 2) return 0.0;
  double mean = 0.0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double s = 0.0;
  for (double v : y) s += (v - mean) * (v - mean);
  return std::sqrt(s / static_cast<double>(y.size() - 1));
}

std::optional<double> meta_number(const db::RigLog& log, const std::string& name, const std::string& key) {
  auto text = log.meta(key);
  if (!text) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text->c_str(), &end);
  if (end == text->c_str() || *end != '\0' || !std::isfinite(v))
    throw InputError(name + ": metadata '" + key + "': expected a number, got '" + *text + "'");
  return v;
}
}  // namespace

double estimate_noise_sigma(const std::vector<double>& y) {
  if (y.size() < 3) return 1.0;
  std::vector<double> d2(y.size() - 2);
  double step = 0.0;
  for (std::size_t k = 1; k + 1 < y.size(); ++k) {
    d2[k - 1] = std::abs(y[k + 1] - 2.0 * y[k] + y[k - 1]);
    const double d = std::abs(y[k] - y[k - 1]);
    if (d > 0.0 && (step == 0.0 || d < step)) step = d;
  }
  const double sigma = 1.4826 * median_of(std::move(d2)) / std::sqrt(6.0);
  const double quantization = step / std::sqrt(12.0);
  const double floor = std::max(quantization, 1e-12 * (1.0 + std::abs(y.front())));
  return std::max(sigma, floor);
}

void savitzky_golay(const std::vector<double>& y, double period_s, int half_width, std::vector<double>* value,
                    std::vector<double>* first, std::vector<double>* second) {
  const int n = static_cast<int>(y.size());
  const int m = std::max(1, std::min(half_width, (n - 1) / 2));
  // Normal equations of the fit beta0 + beta1 j + beta2 j^2 over j = -m..m.
  double s0 = 0, s2 = 0, s4 = 0;
  for (int j = -m; j <= m; ++j) s0 += 1, s2 += double(j) * j, s4 += double(j) * j * j * j;
  const double det = s0 * s4 - s2 * s2;
  value->assign(y.size(), 0.0);
  first->assign(y.size(), 0.0);
  second->assign(y.size(), 0.0);
  for (int k = 0; k < n; ++k) {
    const int c = std::clamp(k, m, n - 1 - m);
    double sy = 0, sjy = 0, sj2y = 0;
    for (int j = -m; j <= m; ++j) {
      const double v = y[c + j];
      sy += v, sjy += j * v, sj2y += double(j) * j * v;
    }
    const double b0 = (s4 * sy - s2 * sj2y) / det;
    const double b2 = (s0 * sj2y - s2 * sy) / det;
    const double b1 = sjy / s2;
    const double j0 = k - c;
    (*value)[k] = b0 + b1 * j0 + b2 * j0 * j0;
    (*first)[k] = (b1 + 2.0 * b2 * j0) / period_s;
    (*second)[k] = 2.0 * b2 / (period_s * period_s);
  }
}

void gaussian_filter(const std::vector<double>& y, double period_s, double sigma_samples, int order,
                     std::vector<double>* out, int* half_width, std::vector<double>* kernel_out) {
  const int m = static_cast<int>(std::ceil(4.0 * sigma_samples));
  const int n = static_cast<int>(y.size());
  std::vector<double> g(2 * m + 1), kernel(2 * m + 1);
  double sum = 0.0;
  for (int j = -m; j <= m; ++j) sum += g[j + m] = std::exp(-0.5 * j * j / (sigma_samples * sigma_samples));
  const double s2 = sigma_samples * sigma_samples;
  // d/dt and d2/dt2 of the kernel (x*g' = (x*g)'; the convolution sums y[k - j] kernel[j]),
  // then corrected for the truncation so that they are exact on a line and a parabola:
  // sum d2 = 0 (else the position itself leaks in), sum j^2 d2 = 2 / T^2, -T sum j d1 = 1.
  double sum_d2 = 0.0;
  for (int j = -m; j <= m; ++j) {
    const double gj = g[j + m] / sum;
    g[j + m] = gj;
    kernel[j + m] = order == 0 ? gj : order == 1 ? -j / s2 * gj : (j * j / s2 - 1.0) / s2 * gj;
    sum_d2 += kernel[j + m];
  }
  if (order > 0) {
    double moment = 0.0;
    for (int j = -m; j <= m; ++j) {
      if (order == 2) kernel[j + m] -= sum_d2 * g[j + m];
      moment += (order == 1 ? -double(j) : double(j) * j) * kernel[j + m];
    }
    const double target = order == 1 ? 1.0 / period_s : 2.0 / (period_s * period_s);
    for (double& c : kernel) c *= target / moment;
  }
  out->assign(y.size(), 0.0);
  for (int k = m; k < n - m; ++k) {
    double acc = 0.0;
    for (int j = -m; j <= m; ++j) acc += y[k - j] * kernel[j + m];
    (*out)[k] = acc;
  }
  *half_width = m;
  if (kernel_out) *kernel_out = kernel;
}

LogData log_data_from_rig_log(const db::RigLog& log, const std::string& name, const plant::Params& base,
                              double geometry_tolerance) {
  LogData out;
  out.name = name;
  for (const char* column : {"t", "u1", "u2", "p1", "p2", "x", "f"})
    if (!log.column_index(column)) throw InputError(name + ": column '" + column + "' missing (rig-log.md)");
  out.t = log.column("t");
  out.u1 = log.column("u1");
  out.u2 = log.column("u2");
  out.p1 = log.column("p1");
  out.p2 = log.column("p2");
  out.x = log.column("x");
  out.f = log.column("f");
  for (const char* column : {"t", "u1", "u2", "p1", "p2", "x", "f"}) {
    const auto& values = log.column(column);
    for (std::size_t k = 0; k < values.size(); ++k)
      if (!std::isfinite(values[k]))
        throw InputError(name + ": column '" + column + "', data row " + std::to_string(k + 1) +
                         ": not a finite number");
  }
  if (out.rows() < 100)
    throw InputError(name + ": too short to identify from (" + std::to_string(out.rows()) + " rows, need 100 or more)");

  out.params = base;
  const auto payload = meta_number(log, name, "payload_kg");
  if (!payload) throw InputError(name + ": metadata 'payload_kg' missing (each experiment's payload must be known)");
  if (*payload < 0.0) throw InputError(name + ": metadata 'payload_kg': must be >= 0");
  out.params[ParamId::payload_kg] = *payload;
  if (auto supply = meta_number(log, name, "supply_pa")) out.params[ParamId::supply_pa] = *supply;
  if (auto period = meta_number(log, name, "sample_period_s")) {
    out.period_s = *period;
  } else {
    std::vector<double> steps(out.rows() - 1);
    for (std::size_t k = 1; k < out.rows(); ++k) steps[k - 1] = out.t[k] - out.t[k - 1];
    out.period_s = median_of(std::move(steps));
  }
  if (!(out.period_s > 0.0)) throw InputError(name + ": metadata 'sample_period_s': must be > 0");

  for (ParamId id : {ParamId::bore_m, ParamId::rod_m, ParamId::stroke_m}) {
    const std::string key(plant::param_info(id).name);
    const auto value = meta_number(log, name, key);
    if (!value) continue;
    const double expected = base[id];
    if (std::abs(*value - expected) > geometry_tolerance * std::max(std::abs(expected), 1e-3))
      throw InputError(name + ": metadata '" + key + "' = " + std::to_string(*value) +
                       " but the identification's geometry has " + std::to_string(expected) +
                       ": a log from another rig geometry (set [parameters." + key + "] start to match)");
  }

  const int half_width = std::max(2, static_cast<int>(std::lround(0.01 / out.period_s)));
  savitzky_golay(out.x, out.period_s, half_width, &out.x_smooth, &out.v_smooth, &out.a_smooth);
  // 4 ms: the bandwidth of the +-10 ms quadratic fit above, about 40 Hz.
  const double sigma_samples = std::max(1.5, 0.002 / out.period_s);
  out.filter_sigma_samples = sigma_samples;
  gaussian_filter(out.x, out.period_s, sigma_samples, 0, &out.xf, &out.filter_half_width, &out.filter_kernel);
  gaussian_filter(out.x, out.period_s, sigma_samples, 1, &out.vf, &out.filter_half_width);
  gaussian_filter(out.x, out.period_s, sigma_samples, 2, &out.af, &out.filter_half_width);
  gaussian_filter(out.p1, out.period_s, sigma_samples, 0, &out.p1f, &out.filter_half_width);
  gaussian_filter(out.p2, out.period_s, sigma_samples, 0, &out.p2f, &out.filter_half_width);
  gaussian_filter(out.f, out.period_s, sigma_samples, 0, &out.ff, &out.filter_half_width);
  out.f_clipped = clipped_at_rail(out.f);
  if (!out.f_clipped.empty()) {
    const int n = static_cast<int>(out.rows()), hw = out.filter_half_width;
    out.f_clipped_near.assign(out.rows(), 0);
    for (int k = 0; k < n; ++k)
      if (out.f_clipped[static_cast<std::size_t>(k)])
        for (int j = std::max(0, k - hw); j <= std::min(n - 1, k + hw); ++j)
          out.f_clipped_near[static_cast<std::size_t>(j)] = 1;
  }
  out.sigma.f = estimate_noise_sigma(out.f);
  out.sigma.p1 = estimate_noise_sigma(out.p1);
  out.sigma.p2 = estimate_noise_sigma(out.p2);
  out.sigma.x = estimate_noise_sigma(out.x);
  return out;
}

std::vector<char> clipped_at_rail(const std::vector<double>& y) {
  std::vector<char> mask;
  if (y.size() < 3) return mask;
  const auto [lo, hi] = std::minmax_element(y.begin(), y.end());
  const double rails[2] = {*lo, *hi};
  if (!(rails[1] > rails[0])) return mask;  // a constant channel is not clipped
  for (double rail : rails) {
    int run = 0, longest = 0;
    for (double v : y) {
      run = v == rail ? run + 1 : 0;
      longest = std::max(longest, run);
    }
    if (longest < 3) continue;
    if (mask.empty()) mask.assign(y.size(), 0);
    for (std::size_t k = 0; k < y.size(); ++k)
      if (y[k] == rail) mask[k] = 1;
  }
  return mask;
}

bool has_stage(const std::vector<Stage>& stages, Stage stage) {
  return std::find(stages.begin(), stages.end(), stage) != stages.end();
}

void check_excitation(const LogData& log, const std::vector<Stage>& stages) {
  // Signal-to-noise of each measured channel: below this nothing but noise moves.
  constexpr double kMinRatio = 20.0;
  const double rf = std_dev(log.f) / log.sigma.f;
  const double rp = std::max(std_dev(log.p1) / log.sigma.p1, std_dev(log.p2) / log.sigma.p2);
  const double rx = std_dev(log.x) / log.sigma.x;
  const bool commands_move = std_dev(log.u1) >= 1e-3 || std_dev(log.u2) >= 1e-3;
  char buf[240];
  for (Stage stage : stages) {
    // What each stage fits: mechanics the motion (x, and f in contact) from the measured
    // pressures; valves the pressures from the commands; joint everything from the commands.
    const bool outputs_move = stage == Stage::mechanics ? (rx >= kMinRatio || rf >= kMinRatio)
                              : stage == Stage::valves  ? rp >= kMinRatio
                                                        : (rf >= kMinRatio || rp >= kMinRatio || rx >= kMinRatio);
    if (!outputs_move) {
      std::snprintf(buf, sizeof buf,
                    "%s: too little excitation for the %s stage (std/noise: force %.1f, pressure %.1f, position %.1f; "
                    "need %.0f)",
                    log.name.c_str(), to_string(stage), rf, rp, rx, kMinRatio);
      throw InputError(buf);
    }
    if (stage != Stage::mechanics && !commands_move)
      throw InputError(log.name + ": too little excitation for the " + to_string(stage) +
                       " stage (the valve commands are constant; a log without valve excitation can only fit "
                       "the mechanics: solver.stages = \"mechanics\")");
  }
}

double FreeParameter::value(double z) const { return kind == Scale::log ? start * std::exp(z) : start + scale * z; }
double FreeParameter::dvalue_dz(double z) const { return kind == Scale::log ? start * std::exp(z) : scale; }
double FreeParameter::z_of(double v) const { return kind == Scale::log ? std::log(v / start) : (v - start) / scale; }

std::vector<FreeParameter> free_parameters(const IdentifyOptions& options) {
  std::vector<FreeParameter> out;
  for (const auto& row : plant::param_table()) {
    const ParameterConfig& c = options.parameters[static_cast<int>(row.id)];
    if (!c.free) continue;
    FreeParameter fp;
    fp.id = row.id;
    fp.kind = c.scale;
    fp.start = c.start;
    if (c.scale == Scale::log) {
      fp.z_lower = std::log(c.lower / c.start);
      fp.z_upper = std::log(c.upper / c.start);
    } else {
      // A typical magnitude: the start value, or a tenth of the range when the start is 0.
      fp.scale = std::abs(c.start) > 0.0 ? std::abs(c.start) : 0.1 * (c.upper - c.lower);
      fp.z_lower = (c.lower - c.start) / fp.scale;
      fp.z_upper = (c.upper - c.start) / fp.scale;
    }
    out.push_back(fp);
  }
  return out;
}

bool in_stage(ParamId id, Stage stage, const std::vector<Stage>& stages) {
  if (stage == Stage::joint) return true;
  switch (id) {
    case ParamId::bore_m:
    case ParamId::rod_m:
    case ParamId::stroke_m:
    case ParamId::ambient_pa:
      return true;  // geometry acts on both the force balance and the chambers
    case ParamId::static_n:
    case ParamId::stribeck_mps:
      // The low-speed friction is left to the joint stage when there is one: the smoothed
      // velocity of the mechanics stage blurs exactly the region (|v| < a few vs) that
      // determines it. Without a joint stage the mechanics stage is all there is.
      return stage == Stage::mechanics && !has_stage(stages, Stage::joint);
    case ParamId::mass_kg:
    case ParamId::viscous_nspm:
    case ParamId::coulomb_n:
    case ParamId::stiffness_npm:
    case ParamId::contact_m:
    case ParamId::env_damping_nspm:
    case ParamId::stop_stiffness_npm:
    case ParamId::stop_damping_nspm:
    case ParamId::payload_kg:
    case ParamId::friction_smoothing_mps:
      return stage == Stage::mechanics;
    default:
      return stage == Stage::valves;
  }
}

plant::Params params_from_z(const plant::Params& base, const std::vector<FreeParameter>& free,
                            const std::vector<double>& z) {
  plant::Params p = base;
  for (std::size_t i = 0; i < free.size(); ++i) p[free[i].id] = free[i].value(z[i]);
  return p;
}

}  // namespace pneuforce::identify::detail
