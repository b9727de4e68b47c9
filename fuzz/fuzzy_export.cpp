// The FLL/FIS exporters (controller/export.hpp) on any valid tuner the fuzzer builds from
// bytes: both texts must be well formed (fuzz/fuzzy_text.hpp reads them back independently of
// the exporter), describe four ordered triangles on the documented ranges with the identity
// rules, and define the same function as the controller's own tuner: the exact centroid of the
// system read back from the text equals FuzzyGainTuner::gain() at every input tried.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

#include "fuzz_support.hpp"
#include "fuzzy_text.hpp"
#include "pneuforce/controller/export.hpp"
#include "pneuforce/controller/fuzzy_tuner.hpp"

using namespace pneuforce;

namespace {

// Consumes 8 bytes as a double (raw bit patterns: the fuzzer reaches denormals, huge values
// and exact ties), or 0 when the input is used up.
double take_double(const std::uint8_t*& data, std::size_t& size) {
  double v = 0.0;
  if (size >= sizeof v) {
    std::memcpy(&v, data, sizeof v);
    data += sizeof v;
    size -= sizeof v;
  }
  return v;
}

// The system read back from the text, mapped affinely onto [0, 1] x [0, 1] (the centroid
// commutes with that map, export.hpp): evaluating it there keeps the engine's moments finite
// for gains near the largest doubles, where the text's own coordinates would overflow them.
controller::fuzzy::MamdaniSiso to_unit_engine(const fuzz::TextSystem& s) {
  fuzz::check(s.input.sets.size() <= 8 && s.output.sets.size() <= 8 && s.rules.size() <= 16, "too many sets or rules");
  controller::fuzzy::Trapezoid in[controller::fuzzy::kMaxSets], out[controller::fuzzy::kMaxSets];
  controller::fuzzy::Rule rules[controller::fuzzy::kMaxRules];
  auto unit = [](const fuzz::TextVariable& v, const fuzz::TextSet& t) {
    const double span = v.hi - v.lo;
    return controller::fuzzy::Trapezoid::triangle((t.a - v.lo) / span, (t.b - v.lo) / span, (t.c - v.lo) / span);
  };
  for (std::size_t i = 0; i < s.input.sets.size(); ++i) in[i] = unit(s.input, s.input.sets[i]);
  for (std::size_t i = 0; i < s.output.sets.size(); ++i) out[i] = unit(s.output, s.output.sets[i]);
  for (std::size_t r = 0; r < s.rules.size(); ++r) rules[r] = {s.rules[r].first, s.rules[r].second};
  controller::fuzzy::MamdaniSiso m;
  std::string why;
  fuzz::check(m.configure({in, s.input.sets.size()}, {out, s.output.sets.size()}, {rules, s.rules.size()}, {0.0, 1.0},
                          {0.0, 1.0}, &why),
              "the exported system does not configure: " + why);
  return m;
}

// True when two corners of the partition that differ in [0, 1] print as one number: a
// breakpoint closer to a neighbour than the double spacing at the range's magnitude
// (out_b1 = 1e-300 on a gain range [1e103, 1e180]), or a corner that is a denormal. The text then holds a zero-width
// set whose centroid is undefined, and no tool can compute the controller's gain from it: that is reported
// (docs/reliability.md, finding F3), and such texts are only checked for being well formed.
bool collapsed(const fuzz::TextVariable& v) {
  const auto& s = v.sets;
  // A denormal corner keeps only a few significant bits: the same loss, in the input's range.
  for (const fuzz::TextSet& t : s)
    for (double corner : {t.a, t.b, t.c})
      if (std::fpclassify(corner) == FP_SUBNORMAL) return true;
  // An edge that was invertible in [0, 1] but, rounded in the text and mapped back, is not.
  const double span = v.hi - v.lo;
  for (const fuzz::TextSet& t : s)
    for (double width : {(t.b - t.a) / span, (t.c - t.b) / span})
      if (width > 0.0 && !std::isfinite(1.0 / width)) return true;
  return !(s[0].c > v.lo && s[1].c > s[0].c && v.hi > s[1].c);  // 0 < b1 < b2 < 1, as printed
}

void check_same_function(const fuzz::TextSystem& text, const controller::FuzzySystemConfig& config,
                         const char* format) {
  fuzz::check(text.input.sets.size() == 4 && text.output.sets.size() == 4 && text.rules.size() == 4,
              std::string(format) + ": not four sets and four rules");
  for (int i = 0; i < 4; ++i)
    fuzz::check(text.rules[i].first == i && text.rules[i].second == i,
                std::string(format) + ": not the identity rules");
  fuzz::check(text.input.lo == 0.0 && text.input.hi == config.input_scale, std::string(format) + ": input range");
  fuzz::check(text.output.lo <= config.gain_min && text.output.hi >= config.gain_max,
              std::string(format) + ": output range");
  if (collapsed(text.input) || collapsed(text.output)) return;  // finding F3, docs/reliability.md
  const controller::fuzzy::MamdaniSiso engine = to_unit_engine(text);
  const controller::FuzzyGainTuner tuner(config);
  const double span = text.output.hi - text.output.lo;
  // The ends and the middle of every interval between input corners. Not the corners
  // themselves: there a set one ulp wide of firing decides, and when the output sets differ in
  // width by 1e38 (out_b2 = 6e-39) the gain jumps across the whole range for a change in the
  // last bit of the input; both systems are right and disagree.
  const double b1 = config.in_b1, b2 = config.in_b2;
  for (double z : {0.0, 0.5 * b1, 0.5 * (b1 + b2), 0.5 * (b2 + 1.0), 1.0}) {
    const double x = z * config.input_scale;
    const double expected = tuner.gain(x);
    // The same normalised input the tuner computed, so that only the text's corners differ.
    const double got = text.output.lo + engine.evaluate(tuner.normalized_input(x)) * span;
    // Every corner in the text rounds once at the magnitude of its range (the 1e-12 relative
    // term: for lo >> span that is most of the error), then the engine's own rounding. A
    // constant gain is exported on a range padded by 1e-9 relative (both tools refuse an empty
    // range), and the documented promise is the constant to within that pad.
    const double pad = config.gain_max == config.gain_min ? span : 0.0;
    // Between two breakpoints a hair apart the gain is ill-conditioned: an input corner's
    // rounding (a few ulps of input_scale) moves a membership by that much of the gap.
    const double gap = std::min({config.in_b1, config.in_b2 - config.in_b1, 1.0 - config.in_b2});
    const double conditioning = span * 8.0 * std::numeric_limits<double>::epsilon() / gap;
    const double tol = 1e-9 * span + 1e-12 * std::fabs(expected) + pad + conditioning + 1e-300;
    if (!(std::fabs(got - expected) <= tol)) {
      char detail[160];
      std::snprintf(detail, sizeof detail, ": exported system computes another gain at input %.17g: %.17g, tuner %.17g",
                    x, got, expected);
      fuzz::fail(std::string(format) + detail);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  controller::FuzzySystemConfig c;
  c.input_scale = take_double(data, size);
  c.in_b1 = take_double(data, size);
  c.in_b2 = take_double(data, size);
  c.out_b1 = take_double(data, size);
  c.out_b2 = take_double(data, size);
  c.gain_min = take_double(data, size);
  c.gain_max = take_double(data, size);
  std::string why;
  if (!c.IsValid(&why)) return 0;  // the exporters are only given valid configurations
  const controller::NamedFuzzySystem system{"alpha1_1", "abs_idf", "alpha1", c};
  const auto fll = fuzz::read_fll(controller::to_fll(system));
  fuzz::check(fll.has_value(), "to_fll wrote text that is not well formed:\n" + controller::to_fll(system));
  check_same_function(*fll, c, "FLL");
  const auto fis = fuzz::read_fis(controller::to_fis(system));
  fuzz::check(fis.has_value(), "to_fis wrote text that is not well formed:\n" + controller::to_fis(system));
  check_same_function(*fis, c, "FIS");
  return 0;
}
