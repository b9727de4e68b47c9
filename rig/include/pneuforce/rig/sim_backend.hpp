#pragma once
// The simulated rig (plant/simulated_rig.hpp) behind the backend interface. The plant keeps
// running while the loop is late: when the loop skips periods, read() first advances the
// plant through them with the last command held, as a real cylinder would.
#include "pneuforce/plant/simulated_rig.hpp"
#include "pneuforce/rig/backend.hpp"

namespace pneuforce::rig {

struct SimBackendOptions {
  plant::SimulatedRigOptions rig{};
  double initial_force_n = 50.0;   // the piston starts at rest in contact with this force
  bool measure_supply = false;     // report ps = supply_pa (+ the pressure sensor's noise)
  RigCommand safe{};
};

class SimBackend final : public Backend {
 public:
  SimBackend(const plant::Params& truth, const SimBackendOptions& options);
  const char* name() const noexcept override { return "sim"; }
  void configure() override;
  void activate() override;
  IoStatus read(double t_s, RigSample* out) noexcept override;
  IoStatus write(double t_s, const RigCommand& command) noexcept override;
  bool deactivate() noexcept override;
  bool measures_supply() const noexcept override { return options_.measure_supply; }
  double air_used_kg() const noexcept override { return rig_.air_used_kg() - air_at_activation_kg_; }
  const char* last_error() const noexcept override { return error_; }

  const plant::SimulatedRig& simulated_rig() const { return rig_; }
  const RigCommand& held_command() const { return held_; }

 private:
  void advance(const RigCommand& command) noexcept;
  SimBackendOptions options_;
  plant::Params truth_;
  plant::SimulatedRig rig_;
  RigCommand held_{};
  double air_at_activation_kg_ = 0.0;
  double rail_low_[2] = {}, rail_high_[2] = {};  // force and pressure converter rails
  const char* error_ = "";
};

}  // namespace pneuforce::rig
