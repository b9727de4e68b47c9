#pragma once
// Display decimation of long traces: a trace of n samples is cut into B buckets of consecutive
// samples and each bucket keeps its minimum and its maximum, in the order they occur, so that a
// peak or a spike of one sample survives at any zoom-out (thinning every n-th sample would drop
// it). The time axis keeps the first and last time of each bucket, so that every trace of a run
// decimated with the same plan shares one x array. Full-resolution samples stay in the database
// and in `pneuforce runs export`; this is for drawing only.
#include <cstddef>
#include <vector>

namespace pneuforce::reports {

struct Decimation {
  std::size_t rows = 0;     // samples in the trace
  std::size_t buckets = 0;  // 0 = keep every sample

  bool active() const { return buckets != 0; }
  // Points a decimated trace has: two per bucket, or every row.
  std::size_t points() const { return active() ? 2 * buckets : rows; }
  // Bucket b covers rows [begin(b), begin(b + 1)); every bucket holds at least two rows.
  std::size_t begin(std::size_t b) const { return b * rows / buckets; }
};

// The plan for a trace of `rows` samples drawn with at most `max_points` points (>= 2): every
// sample when it fits, else max_points/2 buckets.
Decimation plan_decimation(std::size_t rows, std::size_t max_points);

// Min and max of each bucket in order of occurrence (2 values a bucket). Non-finite samples are
// skipped; a bucket with no finite sample gives two NaN (a gap). Without a plan: the values.
std::vector<double> decimate_min_max(const std::vector<double>& values, const Decimation& plan);
// First and last time of each bucket (2 values a bucket), matching decimate_min_max.
std::vector<double> decimate_time(const std::vector<double>& t, const Decimation& plan);

}  // namespace pneuforce::reports
