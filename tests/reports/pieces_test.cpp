// The builder's pieces: escaping, compact numbers, membership functions, TOML systems.
#include <gtest/gtest.h>

#include <cmath>

#include "../../reports/src/fuzzy_systems.hpp"
#include "../../reports/src/html.hpp"
#include "../../reports/src/number_json.hpp"
#include "fixtures.hpp"

namespace pneuforce::reports {
namespace {

TEST(Escape, HtmlReferencesEveryMarkupCharacter) {
  EXPECT_EQ(escape_html("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
  EXPECT_EQ(escape_html("plain 1.5 N"), "plain 1.5 N");
}

TEST(Escape, ScriptJsonCannotCloseTheScriptElement) {
  const nlohmann::json j = {{"title", "</script><!-- & -->"}};
  const auto out = script_json(j);
  EXPECT_EQ(out.find('<'), std::string::npos);
  EXPECT_EQ(out.find('>'), std::string::npos);
  EXPECT_EQ(out.find('&'), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(out), j);  // same value once parsed
  // Invalid UTF-8 in a stored name does not throw.
  EXPECT_NO_THROW(script_json(nlohmann::json{{"name", std::string("bad \xff byte")}}));
}

TEST(NumberJson, CompactStrideAndGaps) {
  std::string out;
  append_json_numbers(out, {0.0, 1.5, NAN, 123456.789, 1e-7, INFINITY}, 1, 6);
  EXPECT_EQ(out, "[0,1.5,null,123457,1e-07,null]");
  EXPECT_NO_THROW(nlohmann::json::parse(out));
  out.clear();
  append_json_numbers(out, {0, 1, 2, 3, 4, 5, 6}, 3, 6);
  EXPECT_EQ(out, "[0,3,6]");
  out.clear();
  append_json_numbers(out, {}, 1, 6);
  EXPECT_EQ(out, "[]");
}

TEST(Membership, UniformPartitionIsARuspiniPartition) {
  for (double z = 0.0; z <= 1.0; z += 0.01) {
    const auto m = memberships(1.0 / 3.0, 2.0 / 3.0, z);
    EXPECT_NEAR(m[0] + m[1] + m[2] + m[3], 1.0, 1e-12) << z;
  }
  EXPECT_EQ(memberships(0.2, 0.7, 0.0)[0], 1.0);
  EXPECT_EQ(memberships(0.2, 0.7, 0.2)[1], 1.0);
  EXPECT_EQ(memberships(0.2, 0.7, 0.7)[2], 1.0);
  EXPECT_EQ(memberships(0.2, 0.7, 1.0)[3], 1.0);
  EXPECT_NEAR(memberships(0.2, 0.7, 0.45)[1], 0.5, 1e-12);
  EXPECT_EQ(memberships(0.2, 0.7, 0.8)[0], 0.0);
}

TEST(FuzzySystems, EveryTableWithSystemKeysIsOneSystem) {
  std::string error;
  const auto systems = fuzzy_systems_from_toml(testing::smfc_toml(0.25, 0.5, 2.0), &error);
  EXPECT_TRUE(error.empty()) << error;
  ASSERT_EQ(systems.size(), 4u);
  EXPECT_EQ(systems[0].name, "smfc.c1");
  EXPECT_EQ(systems[1].name, "smfc.valve1.alpha1");
  EXPECT_EQ(systems[3].name, "smfc.valve1.lambda");
  EXPECT_DOUBLE_EQ(systems[2].input_scale, 50.0);
  EXPECT_DOUBLE_EQ(systems[2].in_b1, 0.25);
  EXPECT_DOUBLE_EQ(systems[2].gain_max, 2.0);
}

TEST(FuzzySystems, MissingKeysTakeTheControllersDefaultsAndBadFilesAreReported) {
  // Read through controller::parse_controller_config: its defaults, its validation.
  std::string error;
  const auto systems = fuzzy_systems_from_toml("kind = \"smfc\"\n[smfc.c1]\ngain_max = 30.0\n", &error);
  EXPECT_TRUE(error.empty()) << error;
  ASSERT_EQ(systems.size(), 4u);
  EXPECT_EQ(systems[0].name, "smfc.c1");
  EXPECT_DOUBLE_EQ(systems[0].gain_max, 30.0);
  EXPECT_DOUBLE_EQ(systems[0].gain_min, 15.0);  // the SMFC's default for c1, not a generic one
  EXPECT_TRUE(fuzzy_systems_from_toml("kind = \"pi\"\n[pi]\nkp = 0.01\n", &error).empty());
  EXPECT_TRUE(error.empty()) << error;
  EXPECT_TRUE(fuzzy_systems_from_toml("kind = \"smfc\"\n[smfc.c1]\nno_such_key = 1.0\n", &error).empty());
  EXPECT_NE(error.find("no_such_key"), std::string::npos) << error;
  EXPECT_TRUE(fuzzy_systems_from_toml("[c1\n", &error).empty());
  EXPECT_FALSE(error.empty());
}

}  // namespace
}  // namespace pneuforce::reports
