#include "pneuforce/rig/backend.hpp"

#include "pneuforce/core/error.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/rig/comedi_backend.hpp"
#include "pneuforce/rig/rig_config.hpp"
#include "pneuforce/rig/sim_backend.hpp"

namespace pneuforce::rig {

namespace {
using Maker = std::unique_ptr<Backend> (*)(const RigConfig&, double payload_kg, double initial_force_n);

std::unique_ptr<Backend> make_sim(const RigConfig& c, double payload_kg, double initial_force_n) {
  plant::Params truth = plant::simulated_rig_params();
  if (!c.sim.named_rig.empty()) {
    const auto named = plant::sim_rig_params(c.sim.named_rig);
    if (!named) throw InputError("sim backend: no simulated rig named '" + c.sim.named_rig + "'");
    truth = *named;
  }
  if (!c.sim.plant_toml.empty()) truth = plant::load_params_toml(c.sim.plant_toml, truth);
  if (payload_kg >= 0.0) truth[plant::ParamId::payload_kg] = payload_kg;
  SimBackendOptions o;
  o.rig.ideal = c.sim.ideal;
  o.rig.seed = c.sim.seed;
  o.rig.period_s = c.period_s;
  o.initial_force_n = initial_force_n;
  o.measure_supply = c.sim.measure_supply;
  o.safe = c.safe;
  return std::make_unique<SimBackend>(truth, o);
}

std::unique_ptr<Backend> make_comedi(const RigConfig& c, double, double) {
  return make_comedi_backend(c.comedi, c.safe);
}

struct Entry {
  const char* name;
  Maker make;
};
constexpr Entry kBackends[] = {{"sim", make_sim}, {"comedi", make_comedi}};
}  // namespace

std::vector<std::string> backend_names() {
  std::vector<std::string> names;
  for (const auto& e : kBackends) names.emplace_back(e.name);
  return names;
}

std::unique_ptr<Backend> make_backend(const std::string& name, const RigConfig& config, double payload_kg,
                                      double initial_force_n) {
  for (const auto& e : kBackends)
    if (name == e.name) return e.make(config, payload_kg, initial_force_n);
  throw InputError("--rig: unknown rig backend '" + name + "' (expected sim or comedi)");
}

}  // namespace pneuforce::rig
