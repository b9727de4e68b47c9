// The TOML writer against the strict reader: what is written reads back exactly.
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "pneuforce/core/error.hpp"
#include "pneuforce/core/toml_reader.hpp"
#include "pneuforce/core/toml_writer.hpp"

namespace pneuforce {
namespace {

TEST(ExactDouble, ShortestTextWithAFloatMark) {
  EXPECT_EQ(exact_double(1.0), "1.0");
  EXPECT_EQ(exact_double(0.1), "0.1");
  EXPECT_EQ(exact_double(-3.0), "-3.0");
  EXPECT_EQ(exact_double(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(exact_double(-2e20), "-2e+20");
  EXPECT_EQ(exact_double(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(exact_double(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(exact_double(std::nan("")), "nan");
}

TEST(ExactDouble, RoundTripsThroughTheReaderBitForBit) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  for (int i = 0; i < 2000; ++i) {
    const double v = std::ldexp(mantissa(rng), exponent(rng));
    const auto table = parse_toml_string("x = " + exact_double(v) + "\n", "round-trip");
    TableReader r(table, "round-trip");
    ASSERT_EQ(r.required_number("x"), v) << exact_double(v);
  }
}

TEST(TomlString, EscapesReadBack) {
  const std::string text = "a \"quoted\" \\ path\nwith\ttabs and \x01 control";
  const auto table = parse_toml_string("s = " + toml_string(text) + "\n", "string");
  TableReader r(table, "string");
  EXPECT_EQ(r.string("s", ""), text);
}

TEST(TomlWriter, TablesKeysAndCommentsReadBackStrictly) {
  TomlWriter w;
  w.comment("written by a test\nsecond line").string("name", "rig \"one\"").integer("seed", 42);
  w.table("plant").number("mass_kg", 0.25, "kg").boolean("ideal", true).raw("gains", "[1.0, 2.5]");
  const std::string text = w.str();
  EXPECT_NE(text.find("# second line\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\n[plant]\nmass_kg = 0.25  # kg\n"), std::string::npos) << text;

  const auto table = parse_toml_string(text, "written");
  TableReader root(table, "written");
  EXPECT_EQ(root.string("name", ""), "rig \"one\"");
  EXPECT_EQ(root.whole_number<int>("seed", 0, 0, 100, "an integer"), 42);
  auto plant = root.table("plant");
  ASSERT_TRUE(plant);
  EXPECT_EQ(plant->required_number("mass_kg"), 0.25);
  EXPECT_TRUE(plant->boolean("ideal", false));
  int count = 0;
  plant->for_each([&](const std::string&, const toml::node& n) { count += n.is_array() ? 1 : 0; });
  EXPECT_EQ(count, 1);
  plant->finish();
  root.finish();
}

TEST(TomlReader, RefusesAnUnknownKeyWithItsLocation) {
  const auto table = parse_toml_string("known = 1.0\nunknown = 2.0\n", "cfg.toml");
  TableReader r(table, "cfg.toml");
  r.number("known", 0.0);
  try {
    r.finish();
    FAIL() << "an unknown key was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cfg.toml:2:1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("unknown"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pneuforce
