#pragma once
// The page being built: HTML body text, the numeric series the charts share, and the chart
// specifications that assets/report.js turns into uPlot charts.
#include <cstddef>
#include <set>
#include <unordered_map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "decimate.hpp"
#include "pneuforce/reports/report.hpp"

namespace pneuforce::reports {

struct SeriesSpec {
  SeriesSpec(std::string label_, int data_, std::string color_ = "", bool dashed_ = false, bool points_ = false)
      : label(std::move(label_)), data(data_), color(std::move(color_)), dashed(dashed_), points(points_) {}
  std::string label;
  int data = -1;          // index returned by Page::add_data
  std::string color;      // CSS colour; empty = from the palette
  bool dashed = false;
  bool points = false;    // markers instead of a line (e.g. every evaluation of a tuning)
  std::string scale = "y";  // "y" or "y2" (right axis)
};

struct XTick {
  double position = 0.0;
  std::string label;
};

struct ChartSpec {
  ChartSpec() = default;
  ChartSpec(std::string title_, std::string x_label_, std::string y_label_, int x_ = -1)
      : title(std::move(title_)), x_label(std::move(x_label_)), y_label(std::move(y_label_)), x(x_) {}
  std::string title, x_label, y_label, y2_label;
  int x = -1;                   // data index of the x values
  std::vector<SeriesSpec> series;
  bool bars = false;            // bar chart (x = slots, nulls = no bar)
  bool log_y = false;
  bool live_legend = true;      // values under the cursor in the legend (time series)
  bool legend = true;           // false: no legend under the chart (small multiples share one)
  std::vector<XTick> x_ticks;   // labelled ticks instead of numbers (bars)
  std::string sync;             // charts with the same key share the cursor
  int height_px = 240;
};

class Page {
 public:
  explicit Page(const ReportOptions& options) : options_(options) {}

  // Stores a series once for all charts that use it (an identical series already stored is
  // shared: the returned index is the same); every `stride`-th value is kept.
  int add_data(const std::vector<double>& values, std::size_t stride = 1, int significant_digits = 0);
  // Stores a sampled trace for drawing, min/max-decimated by `plan` (decimate.hpp); the time
  // axis of the same plan with add_time.
  int add_trace(const std::vector<double>& values, const Decimation& plan, int significant_digits = 0);
  int add_time(const std::vector<double>& t, const Decimation& plan);
  // Appends a chart placeholder to the body; `wide` spans the whole width of a chart grid.
  void add_chart(const ChartSpec& spec);
  void add_heat_map_count() { ++heat_maps_; }
  // A visible line saying what is missing; also kept for the summary.
  void missing(const std::string& run_label, const std::string& what);

  std::string& body() { return body_; }
  // The runs the report holds, so that lineage can link within the page.
  void set_runs(const std::vector<RunData>& runs) {
    for (const auto& r : runs) run_ids_.insert(r.info.id);
  }
  bool has_run(const std::string& id) const { return run_ids_.count(id) != 0; }
  const ReportOptions& options() const { return options_; }
  // How a trace of `rows` samples is drawn (ReportOptions::max_points_per_trace).
  Decimation decimation_for(std::size_t rows) const;

  std::string finish(const std::string& title, ReportSummary* summary);

 private:
  const ReportOptions& options_;
  std::string body_;
  std::string data_json_ = "[";
  int data_count_ = 0;
  std::unordered_map<std::string, int> data_index_;  // serialized series -> index
  nlohmann::json charts_ = nlohmann::json::array();
  std::size_t heat_maps_ = 0;
  std::vector<std::string> notes_;
  std::set<std::string> run_ids_;
};

// The palette, and the colour of series i.
const char* palette_color(std::size_t i);

}  // namespace pneuforce::reports
