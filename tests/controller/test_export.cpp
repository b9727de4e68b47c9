// The FLL and FIS exports against fuzzylite, run as an outside program (it is GPL-licensed and
// never linked): each tuner's file is evaluated by fuzzylite on 1,001 inputs and compared
// with the engine. fuzzylite must be installed (Debian package fuzzylite; the README's test
// command installs it): without it these tests fail, they do not skip.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pneuforce/controller/export.hpp"
#include "pneuforce/controller/fuzzy_tuner.hpp"

namespace pneuforce::controller {
namespace {

constexpr int kResolution = 20000;  // fuzzylite's centroid samples (its default is 100)
constexpr int kInputs = 1001;

bool fuzzylite_installed() { return std::system("command -v fuzzylite > /dev/null 2>&1") == 0; }

std::string temp_path(const std::string& name) { return ::testing::TempDir() + "/pneuforce_export_" + name; }

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// Inputs from 0 to `beyond`*input_scale (1.2 exercises the clamp at the range end).
std::vector<double> inputs(double scale, double beyond = 1.2) {
  std::vector<double> x(kInputs);
  for (int k = 0; k < kInputs; ++k) x[k] = beyond * scale * k / (kInputs - 1);
  return x;
}

// Runs fuzzylite on an FLL file; returns the output for each input (empty on failure).
std::vector<double> fuzzylite_outputs(const std::string& fll_path, const std::vector<double>& x) {
  const std::string in = fll_path + ".in.fld", out = fll_path + ".out.fld";
  std::ostringstream values;
  values.precision(17);
  for (double v : x) values << v << "\n";
  write(in, values.str());
  const std::string cmd = "fuzzylite -i " + fll_path + " -of fld -d " + in + " -o " + out +
                          " -decimals 15 -dheader false -dinputs true > " + out + ".log 2>&1";
  if (std::system(cmd.c_str()) != 0) return {};
  std::ifstream f(out);
  std::vector<double> y;
  double input = 0.0, output = 0.0;
  while (f >> input >> output) y.push_back(output);
  return y;
}

// Two errors of fuzzylite's, none of the engine's:
// - its centroid is the midpoint rule at kResolution samples. On a piecewise-linear aggregate
//   the rule is exact except in the samples that hold a kink, each off by at most
//   h^2*|slope jump|/8 in area (h = range/kResolution): below 1e-8 of the output range for the
//   partitions tested here (measured: at most 3e-9);
// - it compares numbers with an absolute tolerance of 1e-6 (fuzzylite::macheps), so near a set
//   corner a membership is taken at the corner: for output ranges of 1e-3 (alpha2) that moves
//   the centroid by about 1e-9 in absolute terms (measured), whatever the resolution.
// Hence 1e-7 of the range plus 1e-8 absolute. Any real difference (a wrong set, rule or clamp)
// moves the output by 1e-3 of the range or more, far beyond this.
double tolerance(const FuzzySystemConfig& c) { return 1e-7 * (c.gain_max - c.gain_min) + 1e-8; }

void expect_fll_agrees(const NamedFuzzySystem& s) {
  const std::string path = temp_path(s.name + ".fll");
  write(path, to_fll(s, kResolution));
  const auto x = inputs(s.config.input_scale);
  const auto y = fuzzylite_outputs(path, x);
  ASSERT_EQ(y.size(), x.size()) << "fuzzylite could not evaluate " << path;
  const FuzzyGainTuner tuner(s.config);
  double worst = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    worst = std::max(worst, std::fabs(y[k] - tuner.gain(x[k])));
    ASSERT_NEAR(y[k], tuner.gain(x[k]), tolerance(s.config)) << s.name << " at input " << x[k];
  }
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", worst);
  ::testing::Test::RecordProperty(s.name + "_worst_abs_difference", text);
}

TEST(FuzzyliteExport, FuzzyliteIsInstalled) {
  ASSERT_TRUE(fuzzylite_installed())
      << "the fuzzylite program is missing: install the Debian package (apt-get install fuzzylite; the "
         "README's test command does) to check the FLL/FIS exports";
}

TEST(FuzzyliteExport, HandSetDefaultSmfcAgreesWithFuzzylite) {
  ASSERT_TRUE(fuzzylite_installed()) << "fuzzylite missing (apt-get install fuzzylite)";
  const auto systems = fuzzy_systems(builtin_controller_config("smfc"));
  ASSERT_EQ(systems.size(), 4u);
  for (const auto& s : systems) expect_fll_agrees(s);
}

TEST(FuzzyliteExport, TunedSeparateValveSystemsAgreeWithFuzzylite) {
  ASSERT_TRUE(fuzzylite_installed()) << "fuzzylite missing (apt-get install fuzzylite)";
  ControllerConfig c = builtin_controller_config("smfc");
  c.smfc.share_valve_tuners = false;
  c.smfc.valve[1].alpha1 = {3.7, 0.08, 0.91, 0.22, 0.35, 0.013, 0.071};
  c.smfc.valve[1].alpha2 = {42.0, 0.45, 0.5, 0.6, 0.95, 0.0, 0.0031};
  c.smfc.valve[1].lambda = {120.0, 0.3, 0.31, 0.05, 0.9, 0.02, 0.2};
  const auto systems = fuzzy_systems(c);
  ASSERT_EQ(systems.size(), 7u);
  for (std::size_t i = 4; i < systems.size(); ++i) {  // valve 2's own tuners
    EXPECT_EQ(systems[i].name.back(), '2');
    expect_fll_agrees(systems[i]);
  }
}

TEST(FuzzyliteExport, FisDescribesTheSameSystem) {
  // fuzzylite reads MATLAB FIS too: import the FIS, raise the centroid resolution of the
  // engine it builds, and evaluate it like the FLL. A FIS cannot state the input clamp (MATLAB
  // users clamp to Range before evalfis; fuzzylite imports it without lock-range), so the
  // inputs stay inside the range here.
  ASSERT_TRUE(fuzzylite_installed()) << "fuzzylite missing (apt-get install fuzzylite)";
  ControllerConfig c = builtin_controller_config("smfc");
  c.smfc.valve[0].alpha2 = {25.0, 0.2, 0.5, 0.3, 0.8, 0.0005, 0.004};
  const NamedFuzzySystem s = fuzzy_systems(c)[2];
  ASSERT_EQ(s.name, "alpha2_1");
  const std::string fis = temp_path("alpha2_1.fis"), fll = temp_path("alpha2_1_from_fis.fll");
  write(fis, to_fis(s));
  ASSERT_EQ(
      std::system(("fuzzylite -i " + fis + " -if fis -o " + fll + " -of fll -decimals 17 > /dev/null 2>&1").c_str()),
      0);
  std::ifstream in(fll);
  std::stringstream text;
  text << in.rdbuf();
  std::string converted = text.str();
  const auto at = converted.find("Centroid");
  ASSERT_NE(at, std::string::npos) << converted;
  const auto end = converted.find('\n', at);
  converted.replace(at, end - at, "Centroid " + std::to_string(kResolution));
  write(fll, converted);
  const auto x = inputs(s.config.input_scale, 1.0);
  const auto y = fuzzylite_outputs(fll, x);
  ASSERT_EQ(y.size(), x.size()) << converted;
  const FuzzyGainTuner tuner(s.config);
  for (std::size_t k = 0; k < x.size(); ++k) ASSERT_NEAR(y[k], tuner.gain(x[k]), tolerance(s.config)) << x[k];
}

TEST(Export, SystemsNamesAndFormats) {
  EXPECT_TRUE(fuzzy_systems(builtin_controller_config("pi")).empty());
  EXPECT_TRUE(fuzzy_systems(builtin_controller_config("smc")).empty());
  const auto systems = fuzzy_systems(builtin_controller_config("smfc"));
  const char* names[] = {"c1", "alpha1_1", "alpha2_1", "lambda_1"};
  const char* input[] = {"abs_idf", "abs_idf", "abs_df", "abs_s"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(systems[i].name, names[i]);
    EXPECT_EQ(systems[i].input, input[i]);
  }
  const std::string fll = to_fll(systems[0], 500);
  EXPECT_NE(fll.find("range: 0.0 5.0\n  lock-range: true"), std::string::npos) << fll;
  EXPECT_NE(fll.find("range: 15.0 25.0"), std::string::npos);
  EXPECT_NE(fll.find("defuzzifier: Centroid 500"), std::string::npos);
  EXPECT_NE(fll.find("term: Large Triangle 3.33333333333333"), std::string::npos) << fll;
  EXPECT_NE(fll.find(" 5.0 5.0\nOutputVariable"), std::string::npos) << fll;
  EXPECT_NE(fll.find("  default: 20.0\n"), std::string::npos) << fll;
  const std::string fis = to_fis(systems[3]);
  EXPECT_NE(fis.find("Range=[0.0 150.0]"), std::string::npos) << fis;
  EXPECT_NE(fis.find("MF1='Zero':'trimf',[0.05 0.05 "), std::string::npos) << fis;
  EXPECT_NE(fis.find("4, 4 (1) : 1"), std::string::npos);
  // A tuner on the reference's rate names its input so.
  ControllerConfig rate = builtin_controller_config("smfc");
  rate.smfc.valve[0].lambda.input = rate.smfc.valve[1].lambda.input = TunerInput::reference_rate;
  const auto with_rate = fuzzy_systems(rate);
  EXPECT_EQ(with_rate[3].input, "abs_dfr_dt");
  EXPECT_EQ(with_rate[2].input, "abs_df");
  EXPECT_NE(to_fll(with_rate[3], 500).find("InputVariable: abs_dfr_dt"), std::string::npos);
}

}  // namespace
}  // namespace pneuforce::controller
