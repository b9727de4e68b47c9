#pragma once
// Timing statistics of a real-time loop, accumulated without allocating: count, min, mean,
// max and a fixed-bin histogram (2 us bins up to 4 ms, then one overflow bin) from which the
// percentiles are read to the bin's upper edge.
#include <array>
#include <cstdint>
#include <string>

namespace pneuforce::rig {

class TimingStats {
 public:
  static constexpr int kBins = 2000;
  static constexpr double kBinWidthS = 2.0e-6;

  void add(double seconds) noexcept;
  long long count() const { return count_; }
  double min_s() const { return count_ ? min_ : 0.0; }
  double max_s() const { return count_ ? max_ : 0.0; }
  double mean_s() const { return count_ ? sum_ / static_cast<double>(count_) : 0.0; }
  // The upper edge of the bin holding quantile q (max_s() when it falls in the overflow bin).
  double percentile_s(double q) const;
  // bins()[i] counts values in [i, i+1) * kBinWidthS; bins()[kBins] everything beyond.
  const std::array<std::uint32_t, kBins + 1>& bins() const { return bins_; }
  // {"count":..,"min_us":..,"mean_us":..,"p99_us":..,"max_us":..,"bin_us":2,"histogram":[[lo_us,n],..]}
  std::string to_json() const;

 private:
  long long count_ = 0;
  double min_ = 0.0, max_ = 0.0, sum_ = 0.0;
  std::array<std::uint32_t, kBins + 1> bins_{};
};

struct LoopTiming {
  TimingStats wake_latency;           // how late the loop woke after each deadline (realtime pace only)
  TimingStats compute;                // from wake-up to the command written
  long long periods = 0;              // periods executed
  long long missed_periods = 0;       // periods skipped after overruns (never caught up)
  long long overruns = 0;             // periods whose work ended after the next deadline
  long long longest_overrun_run = 0;  // most consecutive overrunning periods
  std::string to_json() const;
};

}  // namespace pneuforce::rig
