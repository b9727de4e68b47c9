#include "pneuforce/plant/params.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "pneuforce/core/error.hpp"
#include "pneuforce/core/toml_reader.hpp"

namespace pneuforce::plant {

namespace {
using P = ParamId;
// The bounds are the identification bounds of the reference rig family (a 20-63 mm bore
// cylinder against a soft spring); geometry and supply have wide physical ranges only.
constexpr ParamInfo kTable[] = {
    {P::bore_m, "bore_m", "m", 0.032, false, 0.005, 0.3},
    {P::rod_m, "rod_m", "m", 0.012, false, 0.0, 0.2},
    {P::stroke_m, "stroke_m", "m", 0.100, false, 0.005, 2.0},
    {P::dead_volume1_m3, "dead_volume1_m3", "m^3", 1.0e-5, false, 1.0e-8, 1.0e-2},
    {P::dead_volume2_m3, "dead_volume2_m3", "m^3", 1.0e-5, false, 1.0e-8, 1.0e-2},
    {P::supply_pa, "supply_pa", "Pa", 6.0e5, false, 1.5e5, 2.0e6},
    {P::ambient_pa, "ambient_pa", "Pa", 101325.0, false, 5.0e4, 1.2e5},
    {P::supply_temp_k, "supply_temp_k", "K", 293.15, false, 200.0, 400.0},
    {P::polytropic_n, "polytropic_n", "-", 1.2, true, 1.0, 1.4},
    {P::mass_kg, "mass_kg", "kg", 0.6, true, 0.05, 20.0},
    {P::payload_kg, "payload_kg", "kg", 0.0, false, 0.0, 100.0},
    {P::viscous_nspm, "viscous_nspm", "N s/m", 40.0, true, 0.0, 1000.0},
    {P::coulomb_n, "coulomb_n", "N", 15.0, true, 0.0, 300.0},
    {P::static_n, "static_n", "N", 25.0, true, 0.0, 400.0},
    {P::stribeck_mps, "stribeck_mps", "m/s", 0.01, true, 1.0e-4, 0.2},
    {P::friction_smoothing_mps, "friction_smoothing_mps", "m/s", 0.002, false, 1.0e-5, 0.05},
    {P::stiffness_npm, "stiffness_npm", "N/m", 1.0e4, true, 1.0e2, 1.0e7},
    {P::contact_m, "contact_m", "m", 0.040, true, 0.0, 2.0},
    {P::env_damping_nspm, "env_damping_nspm", "N s/m", 0.0, false, 0.0, 1.0e4},
    {P::stop_stiffness_npm, "stop_stiffness_npm", "N/m", 1.0e6, false, 1.0e3, 1.0e9},
    {P::stop_damping_nspm, "stop_damping_nspm", "N s/m", 2.0e3, false, 0.0, 1.0e6},
    {P::c_fill1, "c_fill1", "m^3/(s Pa)", 1.2e-8, true, 1.0e-10, 1.0e-6},
    {P::c_exh1, "c_exh1", "m^3/(s Pa)", 1.5e-8, true, 1.0e-10, 1.0e-6},
    {P::c_fill2, "c_fill2", "m^3/(s Pa)", 1.2e-8, true, 1.0e-10, 1.0e-6},
    {P::c_exh2, "c_exh2", "m^3/(s Pa)", 1.5e-8, true, 1.0e-10, 1.0e-6},
    {P::critical_ratio, "critical_ratio", "-", 0.30, true, 0.1, 0.528},
    {P::valve_deadband, "valve_deadband", "-", 0.0, false, 0.0, 0.5},
    {P::valve_lag_s, "valve_lag_s", "s", 0.0, false, 0.0, 0.1},
};
static_assert(std::size(kTable) == kParamCount, "one row per parameter");

std::string format_number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s(buf);
  // Keep TOML floats floats: "1e-05" and "40" read back as the same double, but "40.0" keeps
  // the type stable for readers that care.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}
}  // namespace

std::span<const ParamInfo> param_table() { return kTable; }

const ParamInfo& param_info(ParamId id) { return kTable[static_cast<int>(id)]; }

std::optional<ParamId> find_param(std::string_view name) {
  for (const auto& row : kTable)
    if (row.name == name) return row.id;
  return std::nullopt;
}

Params reference_params() {
  Params p;
  for (const auto& row : kTable) p[row.id] = row.reference;
  return p;
}

Params simulated_rig_params() {
  Params p = reference_params();
  p[P::valve_deadband] = 0.02;
  p[P::valve_lag_s] = 0.003;
  return p;
}

bool is_valid(const Params& p, std::string* error) {
  auto refuse = [&](ParamId id, const std::string& why) {
    if (error) *error = "key '" + std::string(param_info(id).name) + "': " + why;
    return false;
  };
  for (const auto& row : kTable) {
    if (!std::isfinite(p[row.id])) return refuse(row.id, "must be a finite number");
  }
  const P positive[] = {P::bore_m,          P::stroke_m,      P::dead_volume1_m3,
                        P::dead_volume2_m3, P::supply_pa,     P::ambient_pa,
                        P::supply_temp_k,   P::mass_kg,       P::friction_smoothing_mps,
                        P::stribeck_mps,    P::stiffness_npm, P::stop_stiffness_npm};
  for (P id : positive)
    if (!(p[id] > 0.0)) return refuse(id, "must be > 0, got " + format_number(p[id]));
  const P non_negative[] = {P::rod_m,
                            P::payload_kg,
                            P::viscous_nspm,
                            P::coulomb_n,
                            P::static_n,
                            P::env_damping_nspm,
                            P::stop_damping_nspm,
                            P::c_fill1,
                            P::c_exh1,
                            P::c_fill2,
                            P::c_exh2,
                            P::valve_lag_s,
                            P::contact_m};
  for (P id : non_negative)
    if (p[id] < 0.0) return refuse(id, "must be >= 0, got " + format_number(p[id]));
  if (!(p[P::rod_m] < p[P::bore_m])) return refuse(P::rod_m, "must be smaller than bore_m");
  if (!(p[P::critical_ratio] > 0.0 && p[P::critical_ratio] < 1.0))
    return refuse(P::critical_ratio, "must be in (0, 1), got " + format_number(p[P::critical_ratio]));
  if (!(p[P::polytropic_n] >= 1.0 && p[P::polytropic_n] <= 1.67))
    return refuse(P::polytropic_n, "must be in [1, 1.67], got " + format_number(p[P::polytropic_n]));
  if (!(p[P::valve_deadband] >= 0.0 && p[P::valve_deadband] < 1.0))
    return refuse(P::valve_deadband, "must be in [0, 1), got " + format_number(p[P::valve_deadband]));
  if (!(p[P::supply_pa] > p[P::ambient_pa])) return refuse(P::supply_pa, "must exceed ambient_pa");
  if (!(p[P::contact_m] < p[P::stroke_m])) return refuse(P::contact_m, "must be inside the stroke (< stroke_m)");
  return true;
}

namespace {
Params read_params(TableReader& root, const Params& base) {
  // Either a [plant] table or the names at top level; identification files hold more tables
  // and read [plant] themselves.
  std::optional<TableReader> plant_table = root.table("plant");
  TableReader& reader = plant_table ? *plant_table : root;
  Params p = base;
  reader.for_each([&](const std::string& key, const toml::node& value) {
    auto id = find_param(key);
    if (!id) reader.fail(key, "unknown plant parameter (see docs/plant.md for the names)");
    auto number = value.is_integer() ? std::optional<double>(static_cast<double>(*value.value<int64_t>()))
                                     : value.value_exact<double>();
    if (!number) reader.fail(key, "expected a number");
    p[*id] = *number;
  });
  std::string why;
  if (!is_valid(p, &why)) {
    // Re-locate the message on the offending key when it is in the file.
    const auto quote = why.find('\'');
    const auto key = why.substr(quote + 1, why.find('\'', quote + 1) - quote - 1);
    if (reader.has(key)) reader.fail(key, why.substr(why.find(": ") + 2));
    throw InputError(reader.source() + ": " + why);
  }
  if (plant_table) root.finish();
  return p;
}
}  // namespace

Params load_params_toml(const std::string& path, const Params& base) {
  toml::table table = parse_toml_file(path);
  TableReader root(table, path);
  return read_params(root, base);
}

Params params_from_toml_string(std::string_view text, const std::string& source, const Params& base) {
  toml::table table = parse_toml_string(text, source);
  TableReader root(table, source);
  return read_params(root, base);
}

std::string params_to_toml(const Params& p) {
  std::ostringstream out;
  out << "[plant]\n";
  for (const auto& row : kTable) {
    out << row.name << " = " << format_number(p[row.id]) << "  # " << row.unit << "\n";
  }
  return out.str();
}

}  // namespace pneuforce::plant

namespace pneuforce::plant {

Params lab_rig_params() {
  Params p = simulated_rig_params();
  p[ParamId::mass_kg] = 0.9;                            // +50 %
  p[ParamId::viscous_nspm] = 65.0;                      // +62 %
  p[ParamId::coulomb_n] = 21.0;                         // +40 %
  p[ParamId::static_n] = 32.0;                          // +28 %
  p[ParamId::stiffness_npm] = 15000.0;                  // +50 %
  p[ParamId::c_fill1] = p[ParamId::c_fill2] = 0.95e-8;  // -21 %
  p[ParamId::c_exh1] = p[ParamId::c_exh2] = 1.2e-8;     // -20 %
  p[ParamId::valve_deadband] = 0.03;                    // +50 %
  p[ParamId::valve_lag_s] = 0.004;                      // +33 %
  return p;
}

std::vector<std::string> sim_rig_names() { return {"default", "lab"}; }

std::optional<Params> sim_rig_params(std::string_view name) {
  if (name == "default") return simulated_rig_params();
  if (name == "lab") return lab_rig_params();
  return std::nullopt;
}

}  // namespace pneuforce::plant
