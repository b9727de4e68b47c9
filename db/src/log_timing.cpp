// Real timing: jitter accepted up to the profile's tolerance and measured, gaps refused or
// split at, and jittered rows resampled onto the uniform grid identification assumes.
//
// Why resample here rather than teach identification about real times: the identification's
// model is integrated over fixed control periods (row k's command holds for one period), and
// every consumer of a stored run (identify, tune's replay, reports) reads uniform rows. Doing it
// once at import keeps all of them unchanged; the file's own timestamps are kept beside the run
// (an artifact) and the run says what resampling changed.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "pneuforce/core/error.hpp"
#include "profiled_table.hpp"

namespace pneuforce::db::detail {
namespace {

constexpr std::size_t kT = static_cast<std::size_t>(Channel::t);

// Commands and the force reference are held for a whole period by the controller that wrote
// them: a grid row gets row k's value or the time average (HeldResample). Measured channels
// are sampled: linear interpolation at the grid time.
bool is_held(std::size_t c) {
  const auto ch = static_cast<Channel>(c);
  return ch == Channel::u1 || ch == Channel::u2 || ch == Channel::f_ref;
}

std::string ms_text(double s) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6g ms", s * 1e3);
  return buf;
}

double median_step(const std::vector<double>& t) {
  std::vector<double> steps(t.size() - 1);
  for (std::size_t k = 1; k < t.size(); ++k) steps[k - 1] = t[k] - t[k - 1];
  auto mid = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
  std::nth_element(steps.begin(), mid, steps.end());
  return *mid;
}

// Without a nominal period: the mean of the steps within the tolerance of the median (the
// median of jittered steps is itself jittered; the mean over a long log is not, and the steps
// across gaps are left out of it).
double estimated_period(const std::vector<double>& t, double tolerance) {
  const double median = median_step(t);
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 1; k < t.size(); ++k) {
    const double step = t[k] - t[k - 1];
    if (std::abs(step - median) <= tolerance * median) sum += step, ++n;
  }
  return n ? sum / static_cast<double>(n) : median;
}

struct Range {
  std::size_t begin = 0, end = 0;  // rows [begin, end)
};

// Refuses time going back and steps beyond the tolerance (or splits at gaps).
std::vector<Range> check_steps(const ProfiledTable& table, const LogProfile& profile, double period) {
  const auto& t = table.si[kT];
  const double tol = profile.jitter_tolerance;
  std::vector<Range> ranges{{0, t.size()}};
  for (std::size_t k = 1; k < t.size(); ++k) {
    const double step = t[k] - t[k - 1];
    if (step > 0.0 && std::abs(step - period) <= tol * period) continue;
    const std::string where =
        table.source + ":" + std::to_string(table.line(k)) + ": " + table.label[kT] + " (channel 't'): ";
    if (!(step > 0.0))
      throw InputError(where + "expected time to increase, found a step of " + ms_text(step) + " from the row before");
    if (step > period && profile.gaps == GapPolicy::split) {
      ranges.back().end = k;
      ranges.push_back({k, t.size()});
      continue;
    }
    char tol_text[32];
    std::snprintf(tol_text, sizeof tol_text, "%.4g %%", 100.0 * tol);
    throw InputError(
        where + "a step of " + ms_text(step) + " from the row before, beyond the tolerance of " + tol_text +
        " of the " + ms_text(period) + " period ([timing] jitter_tolerance in " + profile.source + ")" +
        (step > period ? "; a gap: set [timing] gaps = \"split\" to import the parts as separate runs" : ""));
  }
  return ranges;
}

TimingReport step_statistics(const ProfiledTable& table, const std::vector<double>& t, std::size_t first_row,
                             double period) {
  TimingReport r;
  r.rows = t.size();
  r.period_s = period;
  if (t.size() < 2) return r;
  const double n = static_cast<double>(t.size() - 1);
  r.mean_step_s = (t.back() - t.front()) / n;
  double ss = 0.0, worst = -1.0;
  for (std::size_t k = 1; k < t.size(); ++k) {
    const double step = t[k] - t[k - 1];
    ss += (step - r.mean_step_s) * (step - r.mean_step_s);
    if (std::abs(step - period) > worst) {
      worst = std::abs(step - period);
      r.worst_step_s = step;
      r.worst_step_at = table.where(first_row + k);
    }
  }
  r.std_step_s = t.size() > 2 ? std::sqrt(ss / (n - 1.0)) : 0.0;
  return r;
}

// y at the grid times by linear interpolation between the rows around each one. A grid time
// just outside the rows (by at most about the jitter) takes the end row's value: extrapolating
// a steep last step could leave the measured range (a pressure below 0 Pa, found by
// fuzz_log_profile), holding it cannot.
void interpolate(const std::vector<double>& t, const double* y, const std::vector<double>& grid,
                 std::vector<double>& out) {
  reserve_column(out, grid.size());
  out.resize(grid.size());
  std::size_t k = 0;
  for (std::size_t j = 0; j < grid.size(); ++j) {
    while (k + 2 < t.size() && t[k + 1] <= grid[j]) ++k;
    const double w = std::clamp((grid[j] - t[k]) / (t[k + 1] - t[k]), 0.0, 1.0);
    // The convex form: exact at both rows and never below the smaller of two positive values
    // (y0 + w*(y1 - y0) cancels to 0 next to a value 1e20 times larger, fuzz_log_profile).
    out[j] = (1.0 - w) * y[k] + w * y[k + 1];
  }
}

// The time average of a signal held from each row's time to the next over [grid_j, grid_j + T).
void hold_average(const std::vector<double>& t, const double* u, const std::vector<double>& grid, double period,
                  std::vector<double>& out) {
  reserve_column(out, grid.size());
  out.resize(grid.size());
  std::size_t k = 0;
  double area = 0.0;  // integral of u from t[0] to t[k]
  auto integral = [&](double tau) {
    while (k + 1 < t.size() && t[k + 1] <= tau) {
      area += u[k] * (t[k + 1] - t[k]);
      ++k;
    }
    return area + u[k] * (tau - t[k]);
  };
  double left = integral(grid.front());
  for (std::size_t j = 0; j < grid.size(); ++j) {
    const double right = integral(grid[j] + period);
    out[j] = (right - left) / period;
    left = right;
  }
}

void measure_change(const char* name, const std::vector<double>& t, const double* raw,
                    const std::vector<double>& grid_y, double period, TimingReport& r) {
  TimingReport::ChannelChange c;
  c.channel = name;
  const std::size_t n = std::min(grid_y.size(), t.size());
  double ss = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    const double d = std::abs(grid_y[j] - raw[j]);
    ss += d * d;
    c.change_max = std::max(c.change_max, d);
  }
  c.change_rms = n ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
  double curvature = 0.0;
  for (std::size_t k = 1; k + 1 < t.size(); ++k) {
    const double h1 = t[k] - t[k - 1], h2 = t[k + 1] - t[k];
    const double d2 = 2.0 * ((raw[k + 1] - raw[k]) / h2 - (raw[k] - raw[k - 1]) / h1) / (h1 + h2);
    curvature = std::max(curvature, std::abs(d2));
  }
  c.interp_error_bound = period * period / 8.0 * curvature;
  r.changes.push_back(c);
}

ProfiledSegment make_segment(const ProfiledTable& table, const LogProfile& profile, Range range, double period) {
  ProfiledSegment seg;
  seg.first_line = table.line(range.begin);
  std::vector<double> t;
  reserve_column(t, range.end - range.begin);
  t.assign(table.si[kT].begin() + static_cast<std::ptrdiff_t>(range.begin),
           table.si[kT].begin() + static_cast<std::ptrdiff_t>(range.end));
  seg.timing = step_statistics(table, t, range.begin, period);
  double worst = 0.0;
  for (std::size_t k = 1; k < t.size(); ++k) worst = std::max(worst, std::abs(t[k] - t[k - 1] - period));
  // Timestamps uniform to the precision a file prints them with are kept as they are.
  seg.timing.resampled = t.size() > 1 && worst > 1e-6 * period;
  seg.timing.commands_averaged = profile.commands == HeldResample::average;
  std::vector<double> grid;
  reserve_column(grid, t.size() + 1);
  grid = t;
  if (seg.timing.resampled) {
    // The grid's origin is fitted to the first second of timestamps (their mean offset from
    // k * period), not the first timestamp alone, which is itself off by up to the jitter. It
    // runs to the grid time nearest the last timestamp; a grid time beyond either end (by at
    // most about the jitter) holds the end row's value (interpolate).
    const std::size_t fit = std::min<std::size_t>(t.size(), static_cast<std::size_t>(std::ceil(1.0 / period)) + 1);
    double origin = 0.0;
    for (std::size_t k = 0; k < fit; ++k) origin += t[k] - static_cast<double>(k) * period;
    origin /= static_cast<double>(fit);
    const auto last = static_cast<std::size_t>(std::max(0.0, std::round((t.back() - origin) / period)));
    grid.resize(last + 1);
    for (std::size_t j = 0; j <= last; ++j) grid[j] = origin + static_cast<double>(j) * period;
  }
  RigLog& log = seg.log;
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    if (c != kT && table.si[c].empty()) continue;
    auto& column = log.add_column(to_string(static_cast<Channel>(c)));
    if (c == kT) continue;  // filled last, from the grid
    const double* raw = table.si[c].data() + range.begin;
    if (!seg.timing.resampled) {
      reserve_column(column, t.size());
      column.assign(raw, raw + t.size());
    } else if (is_held(c) && profile.commands == HeldResample::average) {
      hold_average(t, raw, grid, period, column);
    } else if (is_held(c)) {
      reserve_column(column, grid.size());
      column.resize(grid.size());
      for (std::size_t j = 0; j < grid.size(); ++j) column[j] = raw[std::min(j, t.size() - 1)];
    } else {
      interpolate(t, raw, grid, column);
      measure_change(to_string(static_cast<Channel>(c)), t, raw, column, period, seg.timing);
    }
  }
  log.add_column("t") = std::move(grid);
  seg.raw_t = std::move(t);
  return seg;
}

void add_metadata(const ProfiledTable& table, const LogProfile& profile, std::size_t index, std::size_t count,
                  Range range, ProfiledSegment& seg) {
  RigLog& log = seg.log;
  for (const auto& [k, v] : table.file_metadata) log.set_meta(k, v);
  for (const auto& [k, v] : profile.metadata) log.set_meta(k, v);
  log.set_meta("sample_period_s", format_number(seg.timing.period_s));
  log.set_meta("profile", profile.source);
  if (count > 1) {
    log.set_meta("segment", std::to_string(index + 1) + " of " + std::to_string(count));
    log.set_meta("segment_from", table.where(range.begin));
  }
  log.set_meta("timing", seg.timing.BriefReport());
}

}  // namespace

ProfiledLog segment_and_resample(ProfiledTable table, const LogProfile& profile) {
  const std::size_t rows = table.rows();
  if (table.si[kT].empty()) {
    // No time column: the rows are the profile's period apart by definition.
    table.si[kT].resize(rows);
    for (std::size_t k = 0; k < rows; ++k) table.si[kT][k] = static_cast<double>(k) * *profile.sample_period_s;
    table.label[kT] = "the period";
  }
  double period = profile.sample_period_s.value_or(0.0);
  if (period <= 0.0) {
    if (rows < 2)
      throw InputError(table.source + ": one row and no [metadata] sample_period_s: the period cannot be known");
    period = estimated_period(table.si[kT], profile.jitter_tolerance);
    if (!(period > 0.0))
      throw InputError(table.source + ": " + table.label[kT] + ": the median step is " + ms_text(period) +
                       "; expected time to increase");
  }
  // Times so large that a double cannot resolve a small part of the period (a clock in ms
  // since 1970 read as s, say) would make a grid the strict reader refuses.
  for (std::size_t k = 0; k < rows; ++k)
    if (std::abs(table.si[kT][k]) * 2.3e-16 > 1e-6 * period)
      throw InputError(table.source + ":" + std::to_string(table.line(k)) + ": " + table.label[kT] +
                       " (channel 't'): a time too large to resolve the " + ms_text(period) +
                       " period in double precision; expected a clock from the log's start");
  const std::vector<Range> ranges = check_steps(table, profile, period);
  ProfiledLog out;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    out.segments.push_back(make_segment(table, profile, ranges[i], period));
    add_metadata(table, profile, i, ranges.size(), ranges[i], out.segments.back());
  }
  return out;
}

}  // namespace pneuforce::db::detail

namespace pneuforce::db {

std::string TimingReport::BriefReport() const {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%zu rows, period %.6g ms; steps: mean %.6g ms, std %.4g us, worst %.6g ms (%s)", rows,
                period_s * 1e3, mean_step_s * 1e3, std_step_s * 1e6, worst_step_s * 1e3,
                worst_step_at.empty() ? "-" : worst_step_at.c_str());
  std::string out = buf;
  if (!resampled) return out + "; uniform, not resampled";
  out += "; resampled onto the uniform grid (measured channels linear";
  out += commands_averaged ? ", commands time-averaged per period)" : ", commands per row)";
  for (const auto& c : changes) {
    const char* unit = c.channel == "x" ? "m" : c.channel.front() == 'f' ? "N" : "Pa";
    std::snprintf(buf, sizeof buf, "; %s moved by at most %.3g %s (rms %.3g), interpolation error <= %.3g %s",
                  c.channel.c_str(), c.change_max, unit, c.change_rms, c.interp_error_bound, unit);
    out += buf;
  }
  return out;
}

}  // namespace pneuforce::db
