// Log profiles (db/log_profile.hpp) and plain CSV read through them, on arbitrary bytes. The
// input is a profile and a CSV separated by a line "%%" (no such line: the whole input is a
// CSV read through a fixed LabVIEW-style profile). What is accepted must be a rig log the
// strict reader takes back unchanged from the writer: columns of one length, finite values,
// absolute pressures above 0, commands in [-1.05, 1.05], a uniform time grid.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "pneuforce/db/log_profile.hpp"
#include "pneuforce/db/rig_log.hpp"

using namespace pneuforce;

namespace {

const char* const kFixedProfile =
    "[file]\ndelimiter = \";\"\ndecimal = \",\"\nskip_lines = 1\ncomment = \"#\"\n[timing]\ngaps = \"split\"\n"
    "[metadata]\nrig = \"fuzz\"\npayload_kg = 1\n"
    "[channels.t]\ncolumn = \"t\"\nunit = \"ms\"\n[channels.u1]\ncolumn = 2\nunit = \"V\"\ngain = 0.2\noffset = -1\n"
    "[channels.u2]\ncolumn = \"u2\"\nunit = \"%\"\n[channels.p1]\ncolumn = \"p1\"\nunit = \"bar\"\ngauge = true\n"
    "[channels.p2]\ncolumn = \"p2\"\nunit = \"psi\"\n[channels.x]\ncolumn = \"x\"\nunit = \"mm\"\n"
    "[channels.f]\ncolumn = \"f\"\nunit = \"mV/V\"\ngain = 50\nsign = -1\n";

void check_log(const db::RigLog& log) {
  fuzz::check(log.columns.size() == log.data.size(), "columns and data disagree");
  for (const char* required : {"t", "u1", "u2", "p1", "p2", "x", "f"})
    fuzz::check(log.column_index(required).has_value(), std::string("accepted without column ") + required);
  for (std::size_t c = 0; c < log.columns.size(); ++c) {
    fuzz::check(log.data[c].size() == log.rows(), "ragged columns");
    for (double v : log.data[c]) {
      fuzz::check(std::isfinite(v), "a non-finite value was accepted");
      if (log.columns[c] == "p1" || log.columns[c] == "p2" || log.columns[c] == "ps") fuzz::check(v > 0.0, "a pressure at or below 0 Pa");
      if (log.columns[c] == "u1" || log.columns[c] == "u2") fuzz::check(std::abs(v) <= 1.05, "a command outside [-1.05, 1.05]");
    }
  }
  const std::string text = db::rig_log_to_string(log);
  db::RigLog again;
  fuzz::check(fuzz::loads_or_refuses([&] { again = db::rig_log_from_string(text, "rewritten.log"); }),
              "the rig log made of an accepted file is refused by the strict reader");
  fuzz::check(again.data == log.data, "values change through write and read");
  fuzz::check(again.metadata == log.metadata, "metadata changes through write and read");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input = fuzz::as_text(data, size);
  const std::size_t split = input.find("\n%%\n");
  db::LogProfile profile;
  std::string_view csv = input;
  if (split == std::string_view::npos) {
    profile = db::log_profile_from_string(kFixedProfile, "fixed.toml");
    // The same bytes as a profile too: refused properly or loaded.
    fuzz::loads_or_refuses([&] { db::log_profile_from_string(input, "fuzz.toml"); });
  } else {
    if (!fuzz::loads_or_refuses([&] { profile = db::log_profile_from_string(input.substr(0, split), "fuzz.toml"); })) return 0;
    csv = input.substr(split + 4);
  }
  if (profile.format != db::LogFormat::csv) return 0;
  db::ProfiledLog read;
  if (!fuzz::loads_or_refuses([&] { read = db::profiled_log_from_string(csv, "fuzz.csv", profile); })) return 0;
  fuzz::check(!read.segments.empty(), "accepted with no segment");
  for (const auto& segment : read.segments) {
    check_log(segment.log);
    fuzz::check(std::isfinite(segment.timing.std_step_s) && std::isfinite(segment.timing.mean_step_s), "non-finite jitter figures");
  }
  return 0;
}
