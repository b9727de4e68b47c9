#pragma once
// The plant's parameters, addressed by the names of docs/plant.md. A parameter
// set is a fixed array indexed by ParamId, templated on the scalar so that identification can
// hold ceres::Jet values in the same layout.
#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pneuforce::plant {

enum class ParamId : int {
  bore_m,
  rod_m,
  stroke_m,
  dead_volume1_m3,
  dead_volume2_m3,
  supply_pa,
  ambient_pa,
  supply_temp_k,
  polytropic_n,
  mass_kg,
  payload_kg,
  viscous_nspm,
  coulomb_n,
  static_n,
  stribeck_mps,
  friction_smoothing_mps,
  stiffness_npm,
  contact_m,
  env_damping_nspm,
  stop_stiffness_npm,
  stop_damping_nspm,
  c_fill1,
  c_exh1,
  c_fill2,
  c_exh2,
  critical_ratio,
  valve_deadband,
  valve_lag_s,
  count
};
inline constexpr int kParamCount = static_cast<int>(ParamId::count);

template <class T>
struct ParameterSet {
  std::array<T, kParamCount> values{};
  T& operator[](ParamId id) { return values[static_cast<int>(id)]; }
  const T& operator[](ParamId id) const { return values[static_cast<int>(id)]; }
};
using Params = ParameterSet<double>;

struct ParamInfo {
  ParamId id;
  std::string_view name;
  std::string_view unit;
  double reference;  // the reference rig's value
  bool identified_by_default;
  double lower, upper;  // identification bounds (also the range of "physical" values)
};

// The table of the spec, in ParamId order.
std::span<const ParamInfo> param_table();
const ParamInfo& param_info(ParamId id);
std::optional<ParamId> find_param(std::string_view name);

// The reference rig (valve_deadband = 0 and valve_lag_s = 0: the model without the rig's valve).
Params reference_params();
// The simulated rig's truth: the reference rig with valve_deadband 0.02 and valve_lag_s 0.003.
Params simulated_rig_params();

// Physical validity: positive mass and geometry, 0 < b < 1, rod < bore, ... false with a
// message naming the key when a value is out of range.
bool is_valid(const Params& p, std::string* error);

// Reads `[plant]` keys (or a flat file of name = value) from a TOML file over `base`.
// Unknown names and non-physical values are refused with the key named (InputError).
Params load_params_toml(const std::string& path, const Params& base);
Params params_from_toml_string(std::string_view text, const std::string& source, const Params& base);
// Writes every parameter as `name = value  # unit`, exactly round-trippable.
std::string params_to_toml(const Params& p);

}  // namespace pneuforce::plant

namespace pneuforce::plant {

// A simulated lab rig unlike the built-in defaults (docs/plant.md, "Simulated rigs"): the
// values of tests/data/lab_rig.toml (the tuning evidence's plant). Eight identified parameters
// are 20-62 % away from simulated_rig_params(), and its valve has a 4 ms lag and a 0.03
// deadband (the defaults: 3 ms, 0.02).
Params lab_rig_params();
// The named simulated rigs, for `--rig sim:NAME`: "default" (simulated_rig_params()) and "lab".
std::vector<std::string> sim_rig_names();
// nullopt for a name not in sim_rig_names().
std::optional<Params> sim_rig_params(std::string_view name);

}  // namespace pneuforce::plant
