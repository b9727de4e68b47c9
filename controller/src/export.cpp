#include "pneuforce/controller/export.hpp"

#include <array>
#include <cmath>
#include <sstream>

#include "pneuforce/controller/mamdani.hpp"

namespace pneuforce::controller {

namespace {

// The four triangles of a partition scaled from [0, 1] to [lo, hi], as (left, peak, right).
std::array<std::array<double, 3>, 4> scaled_partition(double b1, double b2, double lo, double hi) {
  std::array<std::array<double, 3>, 4> out{};
  const auto sets = fuzzy::four_set_partition(b1, b2);
  auto map = [&](double y) { return lo + y * (hi - lo); };
  for (std::size_t i = 0; i < 4; ++i) out[i] = {map(sets[i].a), map(sets[i].b), map(sets[i].d)};
  // Keep the range ends exact (lo + 1*(hi - lo) may round away from hi).
  out[0][0] = out[0][1] = out[1][0] = lo;
  out[2][2] = out[3][1] = out[3][2] = hi;
  return out;
}

// A constant gain (gain_min == gain_max) has an empty output range, which neither tool accepts:
// widen it symmetrically by a relative 1e-9; the centroid stays the constant to that order.
std::pair<double, double> output_range(const FuzzySystemConfig& c) {
  if (c.gain_max > c.gain_min) return {c.gain_min, c.gain_max};
  const double pad = 1e-9 * std::max(1.0, std::fabs(c.gain_min));
  return {c.gain_min - pad, c.gain_max + pad};
}

void add(std::vector<NamedFuzzySystem>& out, std::string name, std::string input, std::string output,
         const FuzzySystemConfig& c) {
  if (c.input == TunerInput::reference_rate) input = "abs_dfr_dt";
  out.push_back({std::move(name), std::move(input), std::move(output), c});
}

}  // namespace

std::vector<NamedFuzzySystem> fuzzy_systems(const ControllerConfig& config) {
  std::vector<NamedFuzzySystem> out;
  if (config.kind != ControllerKind::smfc) return out;
  const SmfcConfig& c = config.smfc;
  add(out, "c1", "abs_idf", "c1", c.c1);
  const int valves = c.share_valve_tuners ? 1 : 2;
  for (int i = 0; i < valves; ++i) {
    const std::string n = std::to_string(i + 1);
    add(out, "alpha1_" + n, "abs_idf", "alpha1", c.valve[i].alpha1);
    add(out, "alpha2_" + n, "abs_df", "alpha2", c.valve[i].alpha2);
    add(out, "lambda_" + n, "abs_s", "lambda", c.valve[i].lambda);
  }
  return out;
}

std::string to_fll(const NamedFuzzySystem& s, int centroid_resolution) {
  const FuzzySystemConfig& c = s.config;
  const auto [lo, hi] = output_range(c);
  const auto in = scaled_partition(c.in_b1, c.in_b2, 0.0, c.input_scale);
  const auto out = scaled_partition(c.out_b1, c.out_b2, lo, hi);
  std::ostringstream f;
  f << "# pneuforce SMFC tuner '" << s.name << "' (docs/controller.md): gain = centroid of the\n"
    << "# identity-rule Mamdani system; the input is abs(signal), clamped to its range.\n";
  f << "Engine: " << s.name << "\n";
  f << "InputVariable: " << s.input << "\n  enabled: true\n  range: 0.0 " << exact_double(c.input_scale)
    << "\n  lock-range: true\n";
  for (int i = 0; i < 4; ++i)
    f << "  term: " << fuzzy::kFourSetNames[i] << " Triangle " << exact_double(in[i][0]) << " "
      << exact_double(in[i][1]) << " " << exact_double(in[i][2]) << "\n";
  // No rule can fire only for a tuned set with a gap; the engine then returns the midpoint.
  f << "OutputVariable: " << s.output << "\n  enabled: true\n  range: " << exact_double(lo) << " " << exact_double(hi)
    << "\n  lock-range: false\n  aggregation: Maximum\n  defuzzifier: Centroid " << centroid_resolution
    << "\n  default: " << exact_double(0.5 * (lo + hi)) << "\n  lock-previous: false\n";
  for (int i = 0; i < 4; ++i)
    f << "  term: " << fuzzy::kFourSetNames[i] << " Triangle " << exact_double(out[i][0]) << " "
      << exact_double(out[i][1]) << " " << exact_double(out[i][2]) << "\n";
  f << "RuleBlock: rules\n  enabled: true\n  conjunction: none\n  disjunction: none\n"
    << "  implication: Minimum\n  activation: General\n";
  for (int i = 0; i < 4; ++i)
    f << "  rule: if " << s.input << " is " << fuzzy::kFourSetNames[i] << " then " << s.output << " is "
      << fuzzy::kFourSetNames[i] << "\n";
  return f.str();
}

std::string to_fis(const NamedFuzzySystem& s) {
  const FuzzySystemConfig& c = s.config;
  const auto [lo, hi] = output_range(c);
  const auto in = scaled_partition(c.in_b1, c.in_b2, 0.0, c.input_scale);
  const auto out = scaled_partition(c.out_b1, c.out_b2, lo, hi);
  std::ostringstream f;
  f << "[System]\nName='" << s.name << "'\nType='mamdani'\nVersion=2.0\nNumInputs=1\nNumOutputs=1\n"
    << "NumRules=4\nAndMethod='min'\nOrMethod='max'\nImpMethod='min'\nAggMethod='max'\n"
    << "DefuzzMethod='centroid'\n";
  auto variable = [&](const char* section, const std::string& name, double r0, double r1,
                      const std::array<std::array<double, 3>, 4>& sets) {
    f << "\n[" << section << "]\nName='" << name << "'\nRange=[" << exact_double(r0) << " " << exact_double(r1)
      << "]\nNumMFs=4\n";
    for (int i = 0; i < 4; ++i)
      f << "MF" << i + 1 << "='" << fuzzy::kFourSetNames[i] << "':'trimf',[" << exact_double(sets[i][0]) << " "
        << exact_double(sets[i][1]) << " " << exact_double(sets[i][2]) << "]\n";
  };
  variable("Input1", s.input, 0.0, c.input_scale, in);
  variable("Output1", s.output, lo, hi, out);
  f << "\n[Rules]\n";
  for (int i = 1; i <= 4; ++i) f << i << ", " << i << " (1) : 1\n";
  return f.str();
}

}  // namespace pneuforce::controller
