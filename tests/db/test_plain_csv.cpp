// Plain CSV through a profile: units to SI, the byte-order mark, timing (jitter measured and
// resampled, gaps refused or split), and every refusal naming the file, line, column.
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/log_profile.hpp"
#include "pneuforce/db/rig_log.hpp"

namespace pneuforce::db {
namespace {

using ::testing::HasSubstr;

const char* const kBom = "\xEF\xBB\xBF";

// A LabVIEW-style profile: ';' and decimal commas, a two-line header block, ms, bar gauge, mm,
// commands in volts around 5 V, a load cell in volts read with the opposite sign.
LogProfile labview(const std::string& timing = "") {
  return log_profile_from_string("[file]\ndelimiter = \";\"\ndecimal = \",\"\nskip_lines = 2\n" + timing +
                                     "[metadata]\npayload_kg = 1\n"
                                     "[channels.t]\ncolumn = \"Time (ms)\"\nunit = \"ms\"\n"
                                     "[channels.u1]\ncolumn = \"A (V)\"\nunit = \"V\"\ngain = 0.2\noffset = -1\n"
                                     "[channels.u2]\ncolumn = \"B (V)\"\nunit = \"V\"\ngain = 0.2\noffset = -1\n"
                                     "[channels.p1]\ncolumn = \"P1 (bar)\"\nunit = \"bar\"\ngauge = true\n"
                                     "[channels.p2]\ncolumn = \"P2 (bar)\"\nunit = \"bar\"\ngauge = true\n"
                                     "[channels.x]\ncolumn = \"X (mm)\"\nunit = \"mm\"\n"
                                     "[channels.f]\ncolumn = \"F (V)\"\nunit = \"V\"\ngain = 100\nsign = -1\n",
                                 "lab.toml");
}

const char* const kHeader = "Time (ms);A (V);B (V);P1 (bar);P2 (bar);X (mm);F (V);Note\r\n";

// A number as the file writes it: decimal comma.
std::string comma(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  std::string s = buf;
  for (char& c : s)
    if (c == '.') c = ',';
  return s;
}

// Rows at times_ms with x = 10 mm + 2 mm/ms * t, the other channels constant.
std::string labview_text(const std::vector<double>& times_ms) {
  std::string text = std::string(kBom) + "LabVIEW Measurement\r\n***End_of_Header***\r\n" + kHeader;
  for (double t : times_ms) {
    const double printed = std::round(t * 1e4) / 1e4;  // x follows the time as the file has it
    text += comma("%.4f", printed) + ";6,0;4,0;2,5;1,0;" + comma("%.7f", 10.0 + 2.0 * printed) + ";-0,5;ok\r\n";
  }
  return text;
}

std::string refusal(const std::string& text, const LogProfile& profile) {
  try {
    profiled_log_from_string(text, "bench.csv", profile);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(PlainCsv, ConvertsEveryUnitToSi) {
  const ProfiledLog read = profiled_log_from_string(labview_text({0, 1, 2, 3}), "bench.csv", labview());
  ASSERT_EQ(read.segments.size(), 1u);
  const RigLog& log = read.segments[0].log;
  ASSERT_EQ(log.rows(), 4u);
  EXPECT_DOUBLE_EQ(log.column("t")[3], 0.003);
  EXPECT_NEAR(log.column("u1")[0], 0.2, 1e-15);   // 6 V * 0.2 - 1
  EXPECT_NEAR(log.column("u2")[0], -0.2, 1e-15);  // 4 V
  EXPECT_DOUBLE_EQ(log.column("p1")[0], 351325);  // 2.5 bar gauge + 101325 Pa
  EXPECT_DOUBLE_EQ(log.column("p2")[0], 201325);
  EXPECT_DOUBLE_EQ(log.column("x")[2], 0.014);  // 14 mm
  EXPECT_DOUBLE_EQ(log.column("f")[1], 50.0);   // -(-0.5 V * 100 N/V)
  EXPECT_FALSE(read.segments[0].timing.resampled);
  EXPECT_EQ(log.meta("payload_kg").value(), "1");
  EXPECT_EQ(log.meta("sample_period_s").value(), "0.001");
  EXPECT_EQ(log.meta("profile").value(), "lab.toml");
}

TEST(PlainCsv, JitterIsMeasuredAndResampledOntoTheGrid) {
  // +-50 us on a 1 ms period, a deterministic pattern.
  std::vector<double> t;
  for (int k = 0; k < 200; ++k) t.push_back(k + 0.05 * std::sin(1.7 * k));
  LogProfile profile = labview("[timing]\n");
  profile.sample_period_s = 1e-3;  // the nominal period: the grid's
  const ProfiledLog read = profiled_log_from_string(labview_text(t), "bench.csv", profile);
  ASSERT_EQ(read.segments.size(), 1u);
  const ProfiledSegment& seg = read.segments[0];
  EXPECT_TRUE(seg.timing.resampled);
  EXPECT_NEAR(seg.timing.mean_step_s, (t.back() - t.front()) * 1e-3 / 199, 1e-9);  // t printed to 0.1 us
  EXPECT_GT(seg.timing.std_step_s, 20e-6);
  EXPECT_LT(seg.timing.std_step_s, 80e-6);
  EXPECT_GE(std::abs(seg.timing.worst_step_s - 1e-3), 0.07e-3);
  EXPECT_LE(std::abs(seg.timing.worst_step_s - 1e-3), 0.1e-3);
  EXPECT_THAT(seg.timing.worst_step_at, HasSubstr("line "));
  const RigLog& log = seg.log;
  const auto& grid = log.column("t");
  for (std::size_t j = 1; j < grid.size(); ++j) ASSERT_NEAR(grid[j] - grid[j - 1], 1e-3, 1e-15);
  // x is linear in the file's time, so linear interpolation is exact on it between the rows; a
  // grid time beyond the first or last row holds that row's value (never leaves the measured
  // range: a steep last step extrapolated gave a pressure below 0 Pa, fuzz_log_profile).
  const double first = t.front() * 1e-3, last = std::round(t.back() * 1e4) / 1e7;
  for (std::size_t j = 0; j < grid.size(); ++j) {
    const double x = log.column("x")[j];
    if (grid[j] < first)
      EXPECT_NEAR(x, 0.010 + 2.0 * first, 1e-9) << j;
    else if (grid[j] > last)
      EXPECT_NEAR(x, 0.010 + 2.0 * last, 1e-9) << j;
    else
      EXPECT_NEAR(x, 0.010 + 2.0 * grid[j], 1e-9) << j;
  }
  for (double u : log.column("u1")) EXPECT_NEAR(u, 0.2, 1e-12);  // a held constant stays itself
  EXPECT_EQ(seg.raw_t.size(), t.size());
  EXPECT_NEAR(seg.raw_t[5], t[5] * 1e-3, 0.5e-7);  // as printed, to 0.1 us
  ASSERT_EQ(seg.timing.changes.size(), 4u);
  EXPECT_EQ(seg.timing.changes[2].channel, "x");
  EXPECT_GT(seg.timing.changes[2].change_max, 0.0);
  EXPECT_LE(seg.timing.changes[2].change_max,
            2.0 * (0.05e-3 + 5e-6));  // slope 2 m/s times the jitter and the origin fit
  EXPECT_THAT(log.meta("timing").value(), HasSubstr("resampled"));
}

// A steep step at the end of a jittered log (the fuzz_log_profile regression): the grid's last
// time lies after the last row, and extrapolating 201 kPa -> 2 kPa went below 0 Pa. Every
// resampled value stays within the rows' range.
TEST(PlainCsv, ResamplingNeverLeavesTheMeasuredRange) {
  std::string text = std::string(kHeader);
  const double times_ms[] = {0.0, 1.05, 1.98};
  const double p2_bar[] = {1.0, 1.01, -0.99};  // gauge: 201.3, 202.3 and 2.3 kPa absolute
  for (int k = 0; k < 3; ++k)
    text += comma("%.4f", times_ms[k]) + ";6,0;4,0;2,5;" + comma("%.4f", p2_bar[k]) + ";10,0;-0,5;ok\r\n";
  LogProfile profile = labview("[timing]\n");
  profile.sample_period_s = 1e-3;
  const ProfiledLog read = profiled_log_from_string("header\n***End_of_Header***\n" + text, "steep.csv", profile);
  ASSERT_EQ(read.segments.size(), 1u);
  ASSERT_TRUE(read.segments[0].timing.resampled);
  const auto& p2 = read.segments[0].log.column("p2");
  for (double p : p2) {
    EXPECT_GE(p, 101325.0 - 0.99e5 - 1e-6);
    EXPECT_LE(p, 101325.0 + 1.01e5 + 1e-6);
  }
}

// A finite number of the file that overflows in its unit (1.5e308 bar): refused, not stored as
// infinity (fuzz_log_profile).
TEST(PlainCsv, AValueThatOverflowsInItsUnitIsRefused) {
  std::string text = labview_text({0, 1, 2});
  const std::string row = "1,0000;6,0;4,0;2,5;";
  const auto at = text.find(row);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, row.size(), "1,0000;6,0;4,0;1,5e308;");
  EXPECT_THAT(refusal(text, labview()), HasSubstr("expected a finite absolute pressure above 0 Pa, found inf Pa"));
}

TEST(PlainCsv, AHeldCommandIsKeptPerRowOrTimeAveraged) {
  const std::string channels =
      "[channels.t]\ncolumn = \"t\"\n[channels.u1]\ncolumn = \"u\"\n[channels.u2]\ncolumn = \"u\"\n"
      "[channels.p1]\ncolumn = \"p\"\n[channels.p2]\ncolumn = \"p\"\n[channels.x]\ncolumn = "
      "\"x\"\n[channels.f]\ncolumn = \"x\"\n";
  // The command 0 holds until t = 2.2, then 1 (a step sent late by 0.2 periods).
  const std::string text = "t,u,p,x\n0,0,1e5,0\n1,0,1e5,0\n2.2,1,1e5,0\n3,1,1e5,0\n4,1,1e5,0\n";
  const LogProfile per_row = log_profile_from_string("[metadata]\nsample_period_s = 1\n" + channels, "q.toml");
  RigLog log = profiled_log_from_string(text, "q.csv", per_row).segments.at(0).log;
  ASSERT_EQ(log.rows(), 5u);
  EXPECT_EQ(log.column("u1"), (std::vector<double>{0, 0, 1, 1, 1}));  // row k's command is period k's
  const LogProfile average = log_profile_from_string(
      "[timing]\ncommands = \"average\"\n[metadata]\nsample_period_s = 1\n" + channels, "q.toml");
  log = profiled_log_from_string(text, "q.csv", average).segments.at(0).log;
  ASSERT_EQ(log.rows(), 5u);
  EXPECT_NEAR(log.column("u1")[1], 0.0, 1e-12);
  EXPECT_NEAR(log.column("u1")[2], 0.8, 1e-12);  // [2, 3) holds 0 for 0.2 and 1 for 0.8
  EXPECT_NEAR(log.column("u1")[3], 1.0, 1e-12);
}

TEST(PlainCsv, AGapIsRefusedWithItsLineAndStep) {
  const std::string message = refusal(labview_text({0, 1, 2, 3.5, 4.5}), labview());
  EXPECT_THAT(message, HasSubstr("bench.csv:7:"));  // BOM line, header block, header, rows from line 4
  EXPECT_THAT(message, HasSubstr("column 'Time (ms)'"));
  EXPECT_THAT(message, HasSubstr("a step of 1.5 ms"));
  EXPECT_THAT(message, HasSubstr("25 % of the 1 ms period"));
  EXPECT_THAT(message, HasSubstr("gaps = \"split\""));
}

TEST(PlainCsv, AToleranceSetByTheProfile) {
  const std::vector<double> t = {0, 1, 2.15, 3.15};
  EXPECT_EQ(refusal(labview_text(t), labview()), "accepted");
  EXPECT_THAT(refusal(labview_text(t), labview("[timing]\njitter_tolerance = 0.1\n")),
              HasSubstr("beyond the tolerance of 10 %"));
}

TEST(PlainCsv, GapsSplitIntoSegmentsWhenTheProfileAsks) {
  const ProfiledLog read = profiled_log_from_string(labview_text({0, 1, 2, 10, 11, 12, 13}), "bench.csv",
                                                    labview("[timing]\ngaps = \"split\"\n"));
  ASSERT_EQ(read.segments.size(), 2u);
  EXPECT_EQ(read.segments[0].log.rows(), 3u);
  EXPECT_EQ(read.segments[1].log.rows(), 4u);
  EXPECT_DOUBLE_EQ(read.segments[1].log.column("t")[0], 0.010);
  EXPECT_EQ(read.segments[1].log.meta("segment").value(), "2 of 2");
  EXPECT_EQ(read.segments[1].log.meta("segment_from").value(), "line 7");
  EXPECT_EQ(read.segments[1].first_line, 7);
}

TEST(PlainCsv, TimeGoingBackIsRefused) {
  EXPECT_THAT(refusal(labview_text({0, 1, 0.5}), labview()),
              HasSubstr("bench.csv:6: column 'Time (ms)' (channel 't'): expected time to increase"));
}

TEST(PlainCsv, AMissingColumnIsNamedWithTheHeaderFound) {
  std::string text = labview_text({0, 1});
  text.replace(text.find("X (mm)"), 6, "Y (mm)");
  const std::string message = refusal(text, labview());
  EXPECT_THAT(message, HasSubstr("bench.csv:3:1: column 'X (mm)' (the profile's channels.x.column) is missing"));
  EXPECT_THAT(message, HasSubstr("'Y (mm)'"));
}

TEST(PlainCsv, TheByteOrderMarkIsNamedWhenTheFirstLineIsQuoted) {
  LogProfile p = labview();
  p.skip_lines = 0;
  std::string text = std::string(kBom) + kHeader + "0;5;5;1;1;1;1;a\r\n1;5;5;1;1;1;1;a\r\n";
  text.replace(text.find("X (mm)"), 6, "Y (mm)");
  const std::string message = refusal(text, p);
  EXPECT_THAT(message, HasSubstr("bench.csv:1:1: column 'X (mm)'"));
  EXPECT_THAT(message, HasSubstr("U+FEFF byte-order mark"));
  text.replace(text.find("Y (mm)"), 6, "X (mm)");
  EXPECT_EQ(refusal(text, p), "accepted");
}

TEST(PlainCsv, ValueFaultsNameLineAndColumn) {
  std::string text = labview_text({0, 1, 2});
  std::string bad = text;
  bad.replace(bad.find("2,5", bad.find("\n1,0000")), 3, "2.5");
  EXPECT_THAT(refusal(bad, labview()), HasSubstr("bench.csv:5:16: column 'P1 (bar)' (channel 'p1'): expected a finite "
                                                 "number with a decimal comma, found '2.5'"));
  bad = text;
  bad.replace(bad.find("2,5", bad.find("\n2,0000")), 3, "-1,5");
  EXPECT_THAT(
      refusal(bad, labview()),
      HasSubstr("bench.csv:6:16: column 'P1 (bar)' (channel 'p1'): expected a finite absolute pressure above 0 Pa"));
  EXPECT_THAT(refusal(bad, labview()), HasSubstr("(the file has -1.5 bar gauge)"));
  bad = text;
  bad.replace(bad.find("6,0", bad.find("\n1,0000")), 3, "12,0");
  EXPECT_THAT(refusal(bad, labview()),
              HasSubstr("bench.csv:5:8: column 'A (V)' (channel 'u1'): expected a command in [-1.05, 1.05]"));
  bad = text;
  bad.replace(bad.find(";ok", bad.find("\n1,0000")), 3, "");
  EXPECT_THAT(refusal(bad, labview()), HasSubstr("bench.csv:5:"));
  EXPECT_THAT(refusal(bad, labview()), HasSubstr("expected 8 fields as on line 3, found 7"));
}

TEST(PlainCsv, AFieldCountFaultIsNamedBeforeTheValuesOfItsRow) {
  const std::string text = labview_text({0, 1, 2});
  // One field too many: the message points at where the extra field starts.
  std::string bad = text;
  const std::size_t row = bad.find("\n1,0000") + 1;
  const std::size_t end = bad.find("\r\n", row);
  bad.insert(end, ";extra");
  EXPECT_THAT(refusal(bad, labview()),
              HasSubstr("bench.csv:5:" + std::to_string(end - row + 2) + ": expected 8 fields as on line 3, found 9"));
  // A row that is short and has a bad number: the field count is what the reader says, as the
  // reader that split every line did.
  bad = text;
  bad.replace(bad.find(";ok", row), 3, "");
  bad.replace(bad.find("2,5", row), 3, "2.5");
  EXPECT_THAT(refusal(bad, labview()), HasSubstr("expected 8 fields as on line 3, found 7"));
  // A column no channel reads is not parsed at all.
  bad = text;
  bad.replace(bad.find(";ok", row), 3, ";not a number");
  EXPECT_EQ(refusal(bad, labview()), "accepted");
}

TEST(PlainCsv, EmptyLinesInsideTheDataAreRefusedTrailingOnesAccepted) {
  const std::string text = labview_text({0, 1, 2});
  EXPECT_EQ(refusal(text + "\r\n\r\n", labview()), "accepted");
  std::string bad = text;
  bad.insert(bad.find("\n1,0000") + 1, "\r\n");
  EXPECT_THAT(refusal(bad, labview()),
              HasSubstr("bench.csv:5:1: expected a data row, found an empty line within the data"));
}

TEST(PlainCsv, NoTimeColumnAndASampleIndexUseThePeriod) {
  const std::string channels =
      "[channels.u1]\ncolumn = 2\n[channels.u2]\ncolumn = 2\n[channels.p1]\ncolumn = 3\n[channels.p2]\ncolumn = 3\n"
      "[channels.x]\ncolumn = 4\n[channels.f]\ncolumn = 4\nunit = \"kN\"\n";
  const std::string text = "# written by a scope\n7,0.1,2e5,0.5\n8,0.2,2e5,0.5\n9,0.3,2e5,0.5\n";
  const LogProfile no_time = log_profile_from_string(
      "[file]\nheader = false\ncomment = \"#\"\n[metadata]\nsample_period_s = 0.002\n" + channels, "p.toml");
  RigLog log = profiled_log_from_string(text, "s.csv", no_time).segments.at(0).log;
  ASSERT_EQ(log.rows(), 3u);
  EXPECT_DOUBLE_EQ(log.column("t")[2], 0.004);
  EXPECT_DOUBLE_EQ(log.column("f")[0], 500.0);
  const LogProfile index = log_profile_from_string(
      "[file]\nheader = false\ncomment = \"#\"\n[metadata]\nsample_period_s = 0.002\n[channels.t]\ncolumn = 1\nunit = "
      "\"sample\"\n" +
          channels,
      "p.toml");
  log = profiled_log_from_string(text, "s.csv", index).segments.at(0).log;
  EXPECT_DOUBLE_EQ(log.column("t")[0], 0.014);
  EXPECT_DOUBLE_EQ(log.column("t")[2], 0.018);
}

TEST(PlainCsv, TheNativeReaderAcceptsAByteOrderMarkAndNamesIt) {
  const std::string log = "# pneuforce rig log 1\nt,u1,u2,p1,p2,x,f\n0,0,0,1e5,1e5,0,0\n0.001,0,0,1e5,1e5,0,0\n";
  EXPECT_EQ(rig_log_from_string(kBom + log, "bom.csv").rows(), 2u);
  try {
    rig_log_from_string(std::string(kBom) + "t,u1,u2,p1,p2,x,f\n0,0,0,1e5,1e5,0,0\n", "plain.csv");
    FAIL() << "a plain CSV was accepted as a rig log";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("plain.csv:1:1: expected '# pneuforce rig log 1' as the first line"));
    EXPECT_THAT(e.what(), HasSubstr("after a U+FEFF byte-order mark (accepted)"));
    EXPECT_THAT(e.what(), HasSubstr("--profile"));
  }
  try {
    rig_log_from_string(std::string(kBom) + kBom + log, "twice.csv");
    FAIL() << "a second byte-order mark was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("found '<U+FEFF byte-order mark># pneuforce"));
  }
}

}  // namespace
}  // namespace pneuforce::db
