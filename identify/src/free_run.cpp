// Free-run simulation of an identified model driven by a log's commands: the validation figure
// (nlgreyest's "compare"), which no segment re-initialisation can flatter.
#include <cmath>

#include "internal.hpp"
#include "pneuforce/plant/integrator.hpp"
#include "pneuforce/plant/model.hpp"

namespace pneuforce::identify::detail {

namespace {
double fit_percent(const std::vector<double>& y, const std::vector<double>& yhat) {
  double mean = 0.0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double err = 0.0, spread = 0.0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    err += (y[k] - yhat[k]) * (y[k] - yhat[k]);
    spread += (y[k] - mean) * (y[k] - mean);
  }
  if (spread <= 0.0) return err <= 0.0 ? 100.0 : -INFINITY;
  return 100.0 * (1.0 - std::sqrt(err / spread));
}

double rms_of_difference(const std::vector<double>& y, const std::vector<double>& yhat) {
  double s = 0.0;
  for (std::size_t k = 0; k < y.size(); ++k) s += (y[k] - yhat[k]) * (y[k] - yhat[k]);
  return std::sqrt(s / static_cast<double>(y.size()));
}
}  // namespace

LogFit free_run_fit(const LogData& log, const plant::Params& model_params, const std::string& role) {
  plant::Params p = model_params;
  p[plant::ParamId::payload_kg] = log.params[plant::ParamId::payload_kg];
  p[plant::ParamId::supply_pa] = log.params[plant::ParamId::supply_pa];
  const plant::Model<double> m(p);
  const std::size_t n = log.rows();
  plant::State<double> s0;
  const std::size_t a = 0, b = std::min<std::size_t>(n - 1, 3);
  s0.x = log.x[0];
  s0.v = (log.x[b] - log.x[a]) / (static_cast<double>(b - a) * log.period_s);
  s0.p1 = log.p1[0];
  s0.p2 = log.p2[0];
  s0.xi1 = m.deadband(log.u1[0]);
  s0.xi2 = m.deadband(log.u2[0]);
  plant::Data<double> data;
  plant::reset(data, s0);
  std::vector<double> f(n), p1(n), p2(n), x(n);
  LogFit out;
  out.name = log.name;
  out.role = role;
  const double stroke = p[plant::ParamId::stroke_m];
  for (std::size_t k = 0; k < n; ++k) {
    const auto& st = data.state;
    const bool finite = std::isfinite(st.x) && std::isfinite(st.v) && std::isfinite(st.p1) && std::isfinite(st.p2);
    if (!finite || st.x < -1e-3 || st.x > stroke + 1e-3) {
      out.simulated_ok = false;
      for (std::size_t j = k; j < n; ++j) f[j] = p1[j] = p2[j] = x[j] = NAN;
      break;
    }
    f[k] = m.contact_force(st.x, st.v);
    p1[k] = st.p1;
    p2[k] = st.p2;
    x[k] = st.x;
    if (k + 1 < n) plant::step(m, data, log.u1[k], log.u2[k], log.period_s);
  }
  auto add = [&](const char* name, const std::vector<double>& y, const std::vector<double>& yhat, double sigma) {
    ChannelFit c;
    c.channel = name;
    c.noise_sigma = sigma;
    c.fit_percent = out.simulated_ok ? fit_percent(y, yhat) : NAN;
    c.rms = out.simulated_ok ? rms_of_difference(y, yhat) : NAN;
    out.channels.push_back(c);
  };
  add("f", log.f, f, log.sigma.f);
  add("p1", log.p1, p1, log.sigma.p1);
  add("p2", log.p2, p2, log.sigma.p2);
  add("x", log.x, x, log.sigma.x);
  return out;
}

}  // namespace pneuforce::identify::detail
