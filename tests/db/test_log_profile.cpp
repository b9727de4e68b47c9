// Log profiles: what a profile says is read exactly, and every fault in one is refused with
// the profile's file, line and column and the key.
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/log_profile.hpp"

namespace pneuforce::db {
namespace {

using ::testing::HasSubstr;

// The seven required channels of a CSV profile by header name, SI units.
std::string minimal_channels() {
  return "[channels.t]\ncolumn = \"t\"\n[channels.u1]\ncolumn = \"u1\"\n[channels.u2]\ncolumn = \"u2\"\n"
         "[channels.p1]\ncolumn = \"p1\"\n[channels.p2]\ncolumn = \"p2\"\n[channels.x]\ncolumn = \"x\"\n"
         "[channels.f]\ncolumn = \"f\"\n";
}

std::string without_p1(std::string text) {
  const std::string p1 = "[channels.p1]\ncolumn = \"p1\"\n";
  return text.replace(text.find(p1), p1.size(), "");
}

std::string refusal(const std::string& text) {
  try {
    log_profile_from_string(text, "lab.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(LogProfile, ReadsEveryKindOfKey) {
  const LogProfile p = log_profile_from_string(
      "[file]\ndelimiter = \";\"\ndecimal = \",\"\nskip_lines = 3\ncomment = \"%\"\n"
      "[timing]\njitter_tolerance = 0.1\ngaps = \"split\"\ncommands = \"average\"\n"
      "[metadata]\nrig = \"bench-2\"\npayload_kg = 2.5\nsupply_pa = 6e5\nambient_pa = 99000\n"
      "[channels.t]\ncolumn = 1\nunit = \"ms\"\n"
      "[channels.u1]\ncolumn = \"A\"\nunit = \"V\"\ngain = 0.1\noffset = -0.5\n[channels.u2]\ncolumn = \"B\"\nunit = \"%\"\n"
      "[channels.p1]\ncolumn = \"P1\"\nunit = \"bar\"\ngauge = true\n[channels.p2]\ncolumn = \"P2\"\nunit = \"psi\"\n"
      "[channels.x]\ncolumn = \"X\"\nunit = \"mm\"\n[channels.f]\ncolumn = \"F\"\nunit = \"mV/V\"\ngain = 500\nsign = -1\n",
      "lab.toml");
  EXPECT_EQ(p.delimiter, ';');
  EXPECT_EQ(p.decimal, ',');
  EXPECT_EQ(p.skip_lines, 3);
  EXPECT_EQ(p.comment, "%");
  EXPECT_DOUBLE_EQ(p.jitter_tolerance, 0.1);
  EXPECT_EQ(p.gaps, GapPolicy::split);
  EXPECT_EQ(p.commands, HeldResample::average);
  EXPECT_DOUBLE_EQ(p.ambient_pa, 99000.0);
  EXPECT_EQ(p.channel(Channel::t).index, 1);
  EXPECT_EQ(p.channel(Channel::t).unit, Unit::ms);
  EXPECT_EQ(p.channel(Channel::u1).column, "A");
  EXPECT_DOUBLE_EQ(p.channel(Channel::u1).gain, 0.1);
  EXPECT_DOUBLE_EQ(p.channel(Channel::u1).offset, -0.5);
  EXPECT_TRUE(p.channel(Channel::p1).gauge);
  EXPECT_FALSE(p.channel(Channel::p2).gauge);
  EXPECT_EQ(p.channel(Channel::p2).unit, Unit::psi);
  EXPECT_DOUBLE_EQ(p.channel(Channel::f).sign, -1.0);
  EXPECT_FALSE(p.channel(Channel::f_ref).mapped);
  ASSERT_GE(p.metadata.size(), 3u);
  EXPECT_EQ(p.metadata[0], (std::pair<std::string, std::string>{"rig", "bench-2"}));
  EXPECT_EQ(p.metadata[1], (std::pair<std::string, std::string>{"payload_kg", "2.5"}));
  EXPECT_EQ(p.metadata[2], (std::pair<std::string, std::string>{"supply_pa", "600000"}));
}

TEST(LogProfile, ATabDelimiterAndNoTimeColumnWithAPeriod) {
  std::string text = "[file]\ndelimiter = \"tab\"\nheader = false\n[metadata]\nsample_period_s = 0.002\n";
  for (const char* c : {"u1", "u2", "p1", "p2", "x", "f"}) text += std::string("[channels.") + c + "]\ncolumn = 2\n";
  const LogProfile p = log_profile_from_string(text, "lab.toml");
  EXPECT_EQ(p.delimiter, '\t');
  EXPECT_FALSE(p.header);
  EXPECT_FALSE(p.channel(Channel::t).mapped);
  EXPECT_DOUBLE_EQ(p.sample_period_s.value(), 0.002);
}

struct BadProfile {
  const char* what;
  std::string text;
  const char* where;    // FILE:LINE:COL
  const char* message;  // part of the message
};

TEST(LogProfile, EveryFaultIsRefusedAtItsKey) {
  const std::string ok = minimal_channels();
  const std::vector<BadProfile> cases = {
      {"unknown top-level key", "colour = 1\n" + ok, "lab.toml:1:10", "key 'colour': unknown key"},
      {"unknown key in [file]", "[file]\ndelimitr = \";\"\n" + ok, "lab.toml:2:12", "key 'file.delimitr': unknown key"},
      {"unknown channel", ok + "[channels.q]\ncolumn = \"q\"\n", "lab.toml:15:1", "key 'channels.q': unknown channel"},
      {"unknown unit", "[channels.p1]\ncolumn = \"P\"\nunit = \"atm\"\n" + without_p1(ok), "lab.toml:3:8", "unknown unit 'atm'"},
      {"unit of another quantity", ok + "[channels.ps]\ncolumn = \"ps\"\nunit = \"mm\"\n", "lab.toml:17:8",
       "not a unit of channel 'ps' (expected Pa, kPa, MPa, bar, psi, V or mV)"},
      {"unknown key in a channel", ok + "[channels.ps]\ncolumn = \"ps\"\nscale = 2\n", "lab.toml:17:9", "key 'channels.ps.scale': unknown key"},
      {"volts without a gain", ok + "[channels.ps]\ncolumn = \"ps\"\nunit = \"V\"\n", "lab.toml:17:8", "needs gain"},
      {"a gain on bar", ok + "[channels.ps]\ncolumn = \"ps\"\nunit = \"bar\"\ngain = 2\n", "lab.toml:18:8", "gain and offset apply"},
      {"gauge force", ok + "[channels.f_ref]\ncolumn = \"r\"\ngauge = true\n", "lab.toml:17:9", "only a pressure channel can be gauge"},
      {"sign 2", ok + "[channels.f_ref]\ncolumn = \"r\"\nsign = 2\n", "lab.toml:17:8", "key 'channels.f_ref.sign': expected 1 or -1"},
      {"column 0", ok + "[channels.f_ref]\ncolumn = 0\n", "lab.toml:16:10", "expected a header name or a 1-based column index"},
      {"no column", ok + "[channels.f_ref]\nunit = \"N\"\n", "lab.toml:15:1", "key 'channels.f_ref.column': is required"},
      {"variable in a CSV profile", ok + "[channels.f_ref]\nvariable = \"r\"\n", "lab.toml:16:12", "a CSV profile maps columns"},
      {"two-character delimiter", "[file]\ndelimiter = \";;\"\n" + ok, "lab.toml:2:13", "expected one character"},
      {"decimal equals delimiter", "[file]\ndelimiter = \",\"\ndecimal = \",\"\n" + ok, "lab.toml:3:11", "cannot also be the delimiter"},
      {"unknown format", "[file]\nformat = \"xlsx\"\n" + ok, "lab.toml:2:10", "expected \"csv\" or \"mat\""},
      {"CSV key in a MAT profile", "[file]\nformat = \"mat\"\nskip_lines = 2\n", "lab.toml:3:14", "applies to CSV files only"},
      {"tolerance 1.5", "[timing]\njitter_tolerance = 1.5\n" + ok, "lab.toml:2:20", "expected a fraction of the period in (0, 1)"},
      {"unknown gap policy", "[timing]\ngaps = \"fill\"\n" + ok, "lab.toml:2:8", "expected \"refuse\" or \"split\""},
      {"unknown command resampling", "[timing]\ncommands = \"cubic\"\n" + ok, "lab.toml:2:12", "expected \"per_row\" or \"average\""},
      {"negative payload", "[metadata]\npayload_kg = -1\n" + ok, "lab.toml:2:14", "expected a mass >= 0 kg"},
      {"unknown metadata key", "[metadata]\noperator = \"me\"\n" + ok, "lab.toml:2:12", "key 'metadata.operator': unknown key"},
      {"a required channel missing", ok.substr(0, ok.find("[channels.f]")), "lab.toml", "expected a [channels.f] table"},
      {"a sample index without a period", "[channels.t]\ncolumn = 1\nunit = \"sample\"\n" + ok.substr(ok.find("[channels.u1]")), "lab.toml",
       "sample index: expected [metadata] sample_period_s"},
      {"TOML syntax", "[file\n" + ok, "lab.toml:1:6", "TOML syntax error"},
  };
  for (const auto& c : cases) {
    const std::string message = refusal(c.text);
    EXPECT_THAT(message, HasSubstr(c.where)) << c.what << "\n" << c.text;
    EXPECT_THAT(message, HasSubstr(c.message)) << c.what;
  }
}

TEST(LogProfile, NativeMatMapsTheSevenChannelsByName) {
  const LogProfile p = LogProfile::native_mat();
  std::string why;
  EXPECT_TRUE(p.IsValid(&why)) << why;
  EXPECT_EQ(p.channel(Channel::p1).column, "p1");
  EXPECT_EQ(p.channel(Channel::p1).unit, Unit::Pa);
  EXPECT_EQ(p.metadata_struct, "meta");
}

}  // namespace
}  // namespace pneuforce::db
