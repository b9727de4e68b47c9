// Free-run simulation of an identified model over a whole log (nlgreyest's "compare"), which no
// segment re-initialisation can flatter: the fit % per channel and the traces the report draws.
#include <algorithm>
#include <cmath>

#include "internal.hpp"
#include "pneuforce/plant/integrator.hpp"
#include "pneuforce/plant/model.hpp"

namespace pneuforce::identify::detail {

namespace {
using plant::ParamId;

// 100 (1 - |y - yhat| / |y - mean y|); NaN for a channel that does not move (no spread: a fit %
// says nothing there) or when the simulation diverged.
double fit_percent(const std::vector<double>& y, const std::vector<double>& yhat) {
  double mean = 0.0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double err = 0.0, spread = 0.0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    err += (y[k] - yhat[k]) * (y[k] - yhat[k]);
    spread += (y[k] - mean) * (y[k] - mean);
  }
  if (!(spread > 0.0) || !std::isfinite(err)) return NAN;
  return 100.0 * (1.0 - std::sqrt(err / spread));
}

double rms_of_difference(const std::vector<double>& y, const std::vector<double>& yhat) {
  double s = 0.0;
  for (std::size_t k = 0; k < y.size(); ++k) s += (y[k] - yhat[k]) * (y[k] - yhat[k]);
  return std::sqrt(s / static_cast<double>(y.size()));
}

bool inside(double x, const plant::Params& p) { return std::isfinite(x) && x >= -1e-3 && x <= p[ParamId::stroke_m] + 1e-3; }

// The whole plant driven by the logged commands.
bool plant_run(const LogData& log, const plant::Params& p, std::vector<double>* f, std::vector<double>* p1,
               std::vector<double>* p2, std::vector<double>* x) {
  const plant::Model<double> m(p);
  const std::size_t n = log.rows();
  plant::State<double> s0;
  const std::size_t b = std::min<std::size_t>(n - 1, 3);
  s0.x = log.x[0];
  s0.v = (log.x[b] - log.x[0]) / (static_cast<double>(b) * log.period_s);
  s0.p1 = log.p1[0];
  s0.p2 = log.p2[0];
  s0.xi1 = m.deadband(log.u1[0]);
  s0.xi2 = m.deadband(log.u2[0]);
  plant::Data<double> data;
  plant::reset(data, s0);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& st = data.state;
    if (!inside(st.x, p) || !std::isfinite(st.v) || !std::isfinite(st.p1) || !std::isfinite(st.p2)) return false;
    (*f)[k] = m.contact_force(st.x, st.v);
    (*p1)[k] = st.p1;
    (*p2)[k] = st.p2;
    (*x)[k] = st.x;
    if (k + 1 < n) plant::step(m, data, log.u1[k], log.u2[k], log.period_s);
  }
  return true;
}

// The motion driven by the measured pressures (linear between samples): x, v and the contact
// force, RK4 with sub-steps below the stability limit of the fastest mechanical mode (the
// friction slope near v = 0, the contact spring, the end stops).
bool mechanics_run(const LogData& log, const plant::Params& p, std::vector<double>* f, std::vector<double>* x) {
  const plant::Model<double> m(p);
  const double mass = p[ParamId::mass_kg] + p[ParamId::payload_kg];
  const double pa = p[ParamId::ambient_pa];
  const double friction_slope = std::max(p[ParamId::static_n], p[ParamId::coulomb_n]) / p[ParamId::friction_smoothing_mps];
  const double lambda = (p[ParamId::viscous_nspm] + p[ParamId::env_damping_nspm] + friction_slope) / mass +
                        std::sqrt((p[ParamId::stiffness_npm] + p[ParamId::stop_stiffness_npm]) / mass) +
                        p[ParamId::stop_damping_nspm] / mass;
  const int substeps = std::clamp(static_cast<int>(std::ceil(log.period_s * lambda / 2.5)), 1, 1000);
  const double h = log.period_s / substeps;
  const std::size_t n = log.rows();
  double xs = log.x_smooth[0], vs = log.v_smooth[0];
  for (std::size_t k = 0; k < n; ++k) {
    if (!inside(xs, p) || !std::isfinite(vs)) return false;
    (*f)[k] = m.contact_force(xs, vs);
    (*x)[k] = xs;
    if (k + 1 == n) break;
    const double d0 = m.area1 * (log.p1[k] - pa) - m.area2 * (log.p2[k] - pa);
    const double d1 = m.area1 * (log.p1[k + 1] - pa) - m.area2 * (log.p2[k + 1] - pa);
    auto accel = [&](double xx, double vv, double frac) {
      const double drive = d0 + frac * (d1 - d0);
      return (drive - p[ParamId::viscous_nspm] * vv - m.friction_force(vv) - m.contact_force(xx, vv) +
              m.end_stop_force(xx, vv)) / mass;
    };
    for (int i = 0; i < substeps; ++i) {
      const double f0 = double(i) / substeps, fm = (i + 0.5) / substeps, f1 = (i + 1.0) / substeps;
      const double a1 = accel(xs, vs, f0), x1 = vs;
      const double a2 = accel(xs + 0.5 * h * x1, vs + 0.5 * h * a1, fm), x2 = vs + 0.5 * h * a1;
      const double a3 = accel(xs + 0.5 * h * x2, vs + 0.5 * h * a2, fm), x3 = vs + 0.5 * h * a2;
      const double a4 = accel(xs + h * x3, vs + h * a3, f1), x4 = vs + h * a3;
      xs += h / 6.0 * (x1 + 2.0 * x2 + 2.0 * x3 + x4);
      vs += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
  }
  return true;
}
}  // namespace

LogFit free_run_fit(const LogData& log, const plant::Params& model_params, const std::string& role,
                    Simulation simulation) {
  plant::Params p = model_params;
  p[ParamId::payload_kg] = log.params[ParamId::payload_kg];
  p[ParamId::supply_pa] = log.params[ParamId::supply_pa];
  const std::size_t n = log.rows();
  std::vector<double> f(n, NAN), p1(n, NAN), p2(n, NAN), x(n, NAN);
  LogFit out;
  out.name = log.name;
  out.role = role;
  out.simulation = simulation;
  out.t = log.t;
  switch (simulation) {
    case Simulation::plant: out.simulated_ok = plant_run(log, p, &f, &p1, &p2, &x); break;
    case Simulation::mechanics: out.simulated_ok = mechanics_run(log, p, &f, &x); break;
    case Simulation::valves: out.simulated_ok = valves_free_run(log, p, &p1, &p2); break;
  }
  auto add = [&](const char* name, const std::vector<double>& y, const std::vector<double>& yhat, double sigma) {
    ChannelFit c;
    c.channel = name;
    c.noise_sigma = sigma;
    c.fit_percent = out.simulated_ok ? fit_percent(y, yhat) : NAN;
    c.rms = out.simulated_ok ? rms_of_difference(y, yhat) : NAN;
    out.channels.push_back(c);
    ChannelTrace tr;
    tr.channel = name;
    tr.measured = y;
    tr.simulated = yhat;
    tr.residual.resize(n);
    for (std::size_t k = 0; k < n; ++k) tr.residual[k] = y[k] - yhat[k];
    out.traces.push_back(std::move(tr));
  };
  if (simulation != Simulation::valves) add("f", log.f, f, log.sigma.f);
  if (simulation != Simulation::mechanics) {
    add("p1", log.p1, p1, log.sigma.p1);
    add("p2", log.p2, p2, log.sigma.p2);
  }
  if (simulation != Simulation::valves) add("x", log.x, x, log.sigma.x);
  return out;
}

}  // namespace pneuforce::identify::detail
