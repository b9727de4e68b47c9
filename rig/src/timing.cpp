#include "pneuforce/rig/timing.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

namespace pneuforce::rig {

void TimingStats::add(double seconds) noexcept {
  if (!(seconds >= 0.0)) seconds = 0.0;
  if (count_ == 0) {
    min_ = max_ = seconds;
  } else {
    min_ = std::min(min_, seconds);
    max_ = std::max(max_, seconds);
  }
  sum_ += seconds;
  ++count_;
  const double bin = std::floor(seconds / kBinWidthS);
  ++bins_[bin < kBins ? static_cast<std::size_t>(bin) : static_cast<std::size_t>(kBins)];
}

double TimingStats::percentile_s(double q) const {
  if (count_ == 0) return 0.0;
  const double wanted = std::ceil(q * static_cast<double>(count_));
  double seen = 0.0;
  for (int i = 0; i < kBins; ++i) {
    seen += bins_[static_cast<std::size_t>(i)];
    if (seen >= wanted) return std::min(max_, (i + 1) * kBinWidthS);
  }
  return max_;
}

namespace {
nlohmann::json stats_json(const TimingStats& s) {
  nlohmann::json histogram = nlohmann::json::array();
  const auto& bins = s.bins();
  for (int i = 0; i <= TimingStats::kBins; ++i)
    if (bins[static_cast<std::size_t>(i)])
      histogram.push_back({i * TimingStats::kBinWidthS * 1e6, bins[static_cast<std::size_t>(i)]});
  return {{"count", s.count()},          {"min_us", s.min_s() * 1e6},
          {"mean_us", s.mean_s() * 1e6}, {"p99_us", s.percentile_s(0.99) * 1e6},
          {"max_us", s.max_s() * 1e6},   {"bin_us", TimingStats::kBinWidthS * 1e6},
          {"histogram", histogram}};
}
}  // namespace

std::string TimingStats::to_json() const { return stats_json(*this).dump(); }

std::string LoopTiming::to_json() const {
  nlohmann::json doc = {{"periods", periods},
                        {"missed_periods", missed_periods},
                        {"overruns", overruns},
                        {"longest_overrun_run", longest_overrun_run},
                        {"wake_latency", stats_json(wake_latency)},
                        {"compute", stats_json(compute)}};
  return doc.dump(2);
}

}  // namespace pneuforce::rig
