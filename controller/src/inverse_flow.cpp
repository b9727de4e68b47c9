// The inverses the equivalent control needs: the ISO 6358 valve flow law of plant::Model (the
// flow is linear in the spool opening, so the inverse divides by the flow at full opening), the
// valve deadband, and the Taylor preview of the reference.
#include <algorithm>
#include <cmath>

#include "pneuforce/controller/equivalent_control.hpp"

namespace pneuforce::controller {

double spool_for_mass_flow(const plant::Model<double>& model, double mass_flow_kgps, double pressure_pa,
                           double c_fill, double c_exh) {
  using plant::ParamId;
  if (mass_flow_kgps > 0.0) {
    const double ps = model.p[ParamId::supply_pa];
    // At supply pressure no opening fills; above it filling would empty the chamber.
    if (!(pressure_pa < ps)) return pressure_pa == ps ? 1.0 : 0.0;
    // Model::flow(ps, p, c_fill) (xi = 1) with the ratio p/ps by the model's 1/ps.
    const double full = c_fill * model.flow_gain * ps * model.psi(pressure_pa * model.inv_supply);
    return std::min(mass_flow_kgps / full, 1.0);
  }
  if (mass_flow_kgps < 0.0) {
    const double pa = model.p[ParamId::ambient_pa];
    if (!(pressure_pa > pa)) return pressure_pa == pa ? -1.0 : 0.0;
    const double full = model.flow(pressure_pa, pa, c_exh);
    return std::max(mass_flow_kgps / full, -1.0);
  }
  return 0.0;  // zero or NaN: closed
}

double deadband_inverse(double xi, double deadband) {
  if (!(xi != 0.0) || std::isnan(xi)) return 0.0;
  const double magnitude = std::min(deadband + (1.0 - deadband) * std::min(std::fabs(xi), 1.0), 1.0);
  return xi > 0.0 ? magnitude : -magnitude;
}

PreviewedReference preview_reference(double f, double df, double ddf, double dddf, double h) {
  PreviewedReference r;
  r.dddf = dddf;
  r.ddf = ddf + dddf * h;
  r.df = df + h * (ddf + 0.5 * h * dddf);
  r.f = f + h * (df + 0.5 * h * (ddf + h * dddf / 3.0));
  return r;
}

}  // namespace pneuforce::controller
