#include "pneuforce/rig/sim_backend.hpp"

#include <cmath>

#include "pneuforce/core/error.hpp"

namespace pneuforce::rig {

namespace {
// The two extreme readings of a converter: a sample there means the converter saturated.
void rails(const plant::Channel& c, double* low, double* high) {
  *low = plant::quantize(-1.0e300, c);
  *high = plant::quantize(1.0e300, c);
}
}  // namespace

SimBackend::SimBackend(const plant::Params& truth, const SimBackendOptions& options)
    : options_(options), truth_(truth), rig_(truth, options.rig), held_(options.safe) {}

void SimBackend::configure() {
  std::string why;
  if (!plant::is_valid(truth_, &why)) throw InputError("sim backend: plant parameters: " + why);
  if (!(options_.initial_force_n >= 0.0)) throw InputError("sim backend: initial force must be >= 0 N");
  rig_.reset_to_contact(options_.initial_force_n);
  held_ = options_.safe;
  const plant::SensorSpec& s = rig_.options().sensors;
  rails(s.force, &rail_low_[0], &rail_high_[0]);
  rails(s.pressure, &rail_low_[1], &rail_high_[1]);
}

void SimBackend::activate() {
  held_ = options_.safe;
  air_at_activation_kg_ = rig_.air_used_kg();
}

void SimBackend::advance(const RigCommand& command) noexcept {
  rig_.write_and_advance(command.u1, command.u2, nullptr, nullptr);
}

IoStatus SimBackend::read(double t_s, RigSample* out) noexcept {
  const double period = rig_.options().period_s;
  // Periods the loop skipped still pass for the plant.
  while (rig_.time_s() < t_s - 0.5 * period) advance(held_);
  const auto& st = rig_.true_state();
  if (!(std::isfinite(st.x) && std::isfinite(st.v) && std::isfinite(st.p1) && std::isfinite(st.p2))) {
    error_ = "simulated plant went non-finite";
    return IoStatus::error;
  }
  const plant::RigSample m = rig_.read();
  out->t = t_s;
  out->f = m.f;
  out->p1 = m.p1;
  out->p2 = m.p2;
  out->x = m.x;
  out->f_true = rig_.true_contact_force();
  out->ps = std::nan("");
  if (options_.measure_supply) {
    // The supply sensor shares the chamber sensors' converter; the supply itself is steady.
    out->ps = options_.rig.ideal ? truth_[plant::ParamId::supply_pa]
                                 : plant::quantize(truth_[plant::ParamId::supply_pa], rig_.options().sensors.pressure);
  }
  out->saturated = 0;
  if (!options_.rig.ideal) {
    if (m.f <= rail_low_[0] || m.f >= rail_high_[0]) out->saturated |= kForceBit;
    if (m.p1 <= rail_low_[1] || m.p1 >= rail_high_[1]) out->saturated |= kP1Bit;
    if (m.p2 <= rail_low_[1] || m.p2 >= rail_high_[1]) out->saturated |= kP2Bit;
    // The position converter spans the stroke: its rails are the cylinder's ends, not a fault.
  }
  return IoStatus::ok;
}

IoStatus SimBackend::write(double t_s, const RigCommand& command) noexcept {
  (void)t_s;
  held_ = command;
  advance(command);
  return IoStatus::ok;
}

bool SimBackend::deactivate() noexcept {
  held_ = options_.safe;
  return true;
}

}  // namespace pneuforce::rig
