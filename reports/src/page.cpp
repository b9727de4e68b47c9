#include "page.hpp"

#include "embedded_assets.hpp"
#include "html.hpp"
#include "number_json.hpp"

namespace pneuforce::reports {

const char* palette_color(std::size_t i) {
  static const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                 "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
  return colors[i % (sizeof colors / sizeof colors[0])];
}

int Page::add_data(const std::vector<double>& values, std::size_t stride, int significant_digits) {
  std::string text;
  append_json_numbers(text, values, stride, significant_digits > 0 ? significant_digits : options_.significant_digits);
  // A series the page already holds (the time axis and the reference of every run of one
  // scenario, the summary's traces) is stored once and shared.
  auto [it, inserted] = data_index_.emplace(std::move(text), data_count_);
  if (!inserted) return it->second;
  if (data_count_ != 0) data_json_ += ',';
  data_json_ += it->first;
  return data_count_++;
}

Decimation Page::decimation_for(std::size_t rows) const {
  return plan_decimation(rows, options_.max_points_per_trace);
}

int Page::add_trace(const std::vector<double>& values, const Decimation& plan, int significant_digits) {
  if (!plan.active()) return add_data(values, 1, significant_digits);
  return add_data(decimate_min_max(values, plan), 1, significant_digits);
}

int Page::add_time(const std::vector<double>& t, const Decimation& plan) {
  if (!plan.active()) return add_data(t, 1, 10);
  return add_data(decimate_time(t, plan), 1, 10);
}

void Page::add_chart(const ChartSpec& spec) {
  nlohmann::json series = nlohmann::json::array();
  for (std::size_t i = 0; i < spec.series.size(); ++i) {
    const auto& s = spec.series[i];
    series.push_back({{"label", s.label}, {"data", s.data},
                      {"color", s.color.empty() ? palette_color(i) : s.color},
                      {"dashed", s.dashed}, {"points", s.points}, {"scale", s.scale}});
  }
  nlohmann::json ticks = nlohmann::json::array();
  for (const auto& t : spec.x_ticks) ticks.push_back({{"pos", t.position}, {"label", t.label}});
  const std::size_t index = charts_.size();
  charts_.push_back({{"title", spec.title}, {"x_label", spec.x_label}, {"y_label", spec.y_label},
                     {"y2_label", spec.y2_label}, {"x", spec.x}, {"series", series},
                     {"bars", spec.bars}, {"log_y", spec.log_y}, {"live_legend", spec.live_legend && !spec.bars}, {"legend", spec.legend}, {"x_ticks", ticks},
                     {"sync", spec.sync}, {"height", spec.height_px}});
  body_ += "<div class=\"pf-chart\" data-chart=\"" + std::to_string(index) + "\"></div>\n";
}

void Page::missing(const std::string& run_label, const std::string& what) {
  body_ += "<p class=\"pf-missing\">" + escape_html(what) + "</p>\n";
  notes_.push_back(run_label.empty() ? what : run_label + ": " + what);
}

std::string Page::finish(const std::string& title, ReportSummary* summary) {
  std::string html;
  html.reserve(body_.size() + data_json_.size() + 80000);
  html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  html += "<title>" + escape_html(title) + "</title>\n<style>\n";
  html += assets::uplot_css();
  html += "\n";
  html += assets::report_css();
  html += "\n</style>\n</head>\n<body>\n";
  // The status line comes first and its error hook before any other script, so that an
  // error anywhere (uPlot, the data, the renderer) is written into the page itself, where a
  // reader and the browser test's DOM dump both see it.
  html += "<div id=\"pf-status\" data-status=\"loading\" data-charts-expected=\"" +
          std::to_string(charts_.size()) + "\" data-charts-drawn=\"0\">Drawing charts...</div>\n";
  html += "<script>\n";
  html += assets::report_error_hook_js();
  html += "\n</script>\n";
  html += "<header><h1>" + escape_html(title) + "</h1>";
  if (!options_.generated_at.empty())
    html += "<p class=\"pf-meta\">Generated " + escape_html(options_.generated_at) +
            ". Drag across a chart to zoom, double-click to reset.</p>";
  else
    html += "<p class=\"pf-meta\">Drag across a chart to zoom, double-click to reset.</p>";
  html += "</header>\n<main>\n";
  html += body_;
  html += "</main>\n<script type=\"application/json\" id=\"pf-data\">";
  html += data_json_;
  html += "]</script>\n<script type=\"application/json\" id=\"pf-charts\">";
  html += script_json(charts_);
  html += "</script>\n<script>\n";
  html += assets::uplot_js();
  html += "\n</script>\n<script>\n";
  html += assets::report_js();
  html += "\n</script>\n</body>\n</html>\n";
  if (summary) {
    summary->charts = charts_.size();
    summary->heat_maps = heat_maps_;
    summary->bytes = html.size();
    summary->notes = notes_;
  }
  return html;
}

}  // namespace pneuforce::reports
