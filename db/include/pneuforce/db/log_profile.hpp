#pragma once
// Log profiles: how one lab's logs (plain CSV as DAQ programs write it, or MATLAB .mat files)
// map onto pneuforce's channels, written once as a small TOML file and reused for every file.
// docs/log-profiles.md documents the keys; a profile is read strictly (an unknown key or unit
// is refused with FILE:LINE:COL).
//
// Reading a file through a profile converts every mapped channel to SI (absolute pressures),
// checks the timing against the profile's tolerance, and resamples jittered timestamps onto a
// uniform grid, so that what comes out is a rig log identification can use unchanged. The
// file's real timestamps and the jitter statistics come out beside it (ProfiledLog).
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pneuforce/db/rig_log.hpp"

namespace pneuforce::db {

enum class LogFormat { csv, mat };
// What the file's number is in. value_SI = sign * (scale(unit) * raw) for the physical units,
// sign * (gain * raw + offset) for the voltage units (gain in SI per file unit), plus the
// ambient pressure for a gauge pressure. `sample` is a time given as a sample index.
enum class Unit { Pa, kPa, MPa, bar, psi, m, mm, um, s, ms, us, sample, N, kN, V, mV, mV_per_V, normalized, percent };
const char* to_string(Unit unit);

// The channels a profile maps, in the order of a rig log's columns.
enum class Channel { t, u1, u2, p1, p2, x, f, f_ref, ps };
inline constexpr std::size_t kChannelCount = 9;
const char* to_string(Channel channel);
bool is_required(Channel channel);  // t is required only as time: it may be absent with a period

struct ChannelMap {
  bool mapped = false;
  std::string column;            // CSV header name or MAT variable name ("" when by index)
  int index = 0;                 // 1-based CSV field or MAT matrix column; 0 = by name / whole vector
  Unit unit = Unit::s;
  double gain = 1.0, offset = 0.0;
  double sign = 1.0;
  bool gauge = false;            // pressures only: ambient_pa is added
  int line = 0;                  // where the channel's table is in the profile (for messages)
};

enum class GapPolicy { refuse, split };
// How a held channel (u1, u2, f_ref: one value per control period) goes onto the grid when the
// rows are resampled. per_row: grid row k gets row k's value, the command of control period k
// as the controller sent it (the switching time is off by at most the jitter; no value is
// invented). average: the time average over the grid period of the value held from each row's
// timestamp to the next (for a loop that wrote its outputs at the jittered times; it blends
// neighbouring commands, which a valve's deadband does not).
enum class HeldResample { per_row, average };

struct LogProfile {
  std::string source;            // the profile's file name, for messages
  LogFormat format = LogFormat::csv;
  char delimiter = ',';
  char decimal = '.';
  int skip_lines = 0;            // lines before the header row (a LabVIEW header block)
  bool header = true;            // false: columns by 1-based index only
  std::string comment;           // lines starting with it are skipped ("" = none)
  double ambient_pa = 101325.0;  // added to gauge pressures
  double jitter_tolerance = 0.25;  // a step may differ from the period by this fraction
  GapPolicy gaps = GapPolicy::refuse;
  HeldResample commands = HeldResample::per_row;
  std::array<ChannelMap, kChannelCount> channels{};
  // Metadata the logs lack, in the rig log's keys (rig, name, payload_kg, supply_pa, bore_m,
  // rod_m, stroke_m, sample_period_s), in the profile's order.
  std::vector<std::pair<std::string, std::string>> metadata;
  std::optional<double> sample_period_s;
  std::string metadata_struct;   // MAT only: a struct variable whose char fields are metadata
  bool metadata_struct_required = true;  // refuse a file without it (native_mat: optional)

  const ChannelMap& channel(Channel c) const { return channels[static_cast<std::size_t>(c)]; }
  bool IsValid(std::string* error) const;
  // The mapping of pneuforce's own .mat export: variables t, u1, ... in SI, metadata from the
  // struct `meta` (what `runs export --format mat` writes).
  static LogProfile native_mat();
};

// Reads a profile strictly; InputError "FILE:LINE:COL: key 'channels.p1.unit': ..." on a fault.
LogProfile load_log_profile(const std::string& path);
LogProfile log_profile_from_string(std::string_view text, const std::string& source_name);

// Timing of a file as read (before resampling), per segment.
struct TimingReport {
  std::size_t rows = 0;
  double period_s = 0.0;          // the grid's period (sample_period_s, or the median step)
  double mean_step_s = 0.0, std_step_s = 0.0;
  double worst_step_s = 0.0;      // the step farthest from the period
  std::string worst_step_at;      // "line 123" or "element 123"
  bool resampled = false;         // false when the timestamps were already uniform
  bool commands_averaged = false; // HeldResample::average
  // Per measured channel (p1, p2, x, f when mapped): how far resampling moved a value from the
  // raw value of the same row, and a bound on linear interpolation's own error
  // (T^2/8 * max |y''|, with y'' from the data's second differences, so noise included).
  struct ChannelChange {
    std::string channel;
    double change_rms = 0.0, change_max = 0.0, interp_error_bound = 0.0;
  };
  std::vector<ChannelChange> changes;
  std::string BriefReport() const;
};

struct ProfiledSegment {
  RigLog log;                     // SI, uniform time grid, metadata of the profile
  std::vector<double> raw_t;      // the file's own timestamps of the rows used, in s
  TimingReport timing;
  int first_line = 0;             // where the segment starts in the file (line or element)
};

struct ProfiledLog {
  std::vector<ProfiledSegment> segments;  // one unless the profile splits at gaps
};

// Reads a plain CSV or a .mat file through a profile. Refusals name the file and the line
// (CSV) or element (MAT) and the column or variable; a gap beyond the tolerance refuses the
// file unless the profile splits.
ProfiledLog read_profiled_log(const std::string& path, const LogProfile& profile);
ProfiledLog profiled_log_from_string(std::string_view text, const std::string& source_name, const LogProfile& profile);
// The segments' logs only: what identification reads (one log per segment).
std::vector<RigLog> read_rig_log(const std::string& path, const LogProfile& profile);

}  // namespace pneuforce::db
