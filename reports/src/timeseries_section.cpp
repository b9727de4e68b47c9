// Simulation, deployment and experiment runs: the samples over time (the paper's Figs. 5-9).
#include <algorithm>
#include <cmath>
#include <map>

#include "html.hpp"
#include "sections.hpp"

namespace pneuforce::reports {
namespace {

// The columns of one run placed in the page once each, min/max-decimated on one plan so that
// they share the time axis.
class RunColumns {
 public:
  RunColumns(Page& page, const db::RigLog& log) : page_(page), log_(log), plan_(page.decimation_for(log.rows())) {}

  // A column the controller filled: the rig writes 0 for what a controller does not compute
  // (PI has no sliding variable or gains), so a column that is 0 or non-finite throughout is
  // treated as absent.
  bool present(const std::string& name) const { return log_.column_index(name).has_value(); }
  bool has(const std::string& name) const {
    if (!log_.column_index(name)) return false;
    for (double v : log_.column(name))
      if (std::isfinite(v) && v != 0.0) return true;
    return false;
  }
  void mark_plotted(const std::string& name) { used_.push_back(name); }
  bool same(const std::string& a, const std::string& b) const { return log_.column(a) == log_.column(b); }
  int get(const std::string& name, double scale = 1.0) {
    const std::string key = name + "*" + std::to_string(scale);
    auto it = placed_.find(key);
    if (it != placed_.end()) return it->second;
    int index;
    if (name == "t") {
      index = page_.add_time(log_.column(name), plan_);
    } else if (scale == 1.0) {
      index = page_.add_trace(log_.column(name), plan_);
    } else {
      std::vector<double> scaled = log_.column(name);
      for (auto& v : scaled) v *= scale;
      index = page_.add_trace(scaled, plan_);
    }
    used_.push_back(name);
    return placed_[key] = index;
  }
  int computed(const std::vector<double>& values) { return page_.add_trace(values, plan_); }
  const Decimation& plan() const { return plan_; }
  const std::vector<std::string>& used() const { return used_; }

 private:
  Page& page_;
  const db::RigLog& log_;
  Decimation plan_;
  std::map<std::string, int> placed_;
  std::vector<std::string> used_;
};

ChartSpec time_chart(const std::string& title, const std::string& y_label, int t, const std::string& sync) {
  ChartSpec c;
  c.title = title;
  c.x_label = "t (s)";
  c.y_label = y_label;
  c.x = t;
  c.sync = sync;
  return c;
}

// One chart per adapted gain kind, valve 1 and valve 2 as series (same unit on one axis).
void add_gain_charts(Page& page, RunColumns& cols, int t, const std::string& sync) {
  struct Gain { const char* title; const char* unit; const char* v1; const char* v2; };
  const Gain gains[] = {{"Adapted gain c1", "1/s", "c1", nullptr},
                        {"Adapted gain alpha_i1 (on IdF)", "1/(N s)", "alpha1_1", "alpha1_2"},
                        {"Adapted gain alpha_i2 (on dF)", "1/N", "alpha2_1", "alpha2_2"},
                        {"Adapted gain Lambda_i (switching)", "1", "lambda_1", "lambda_2"}};
  bool any = false;
  for (const auto& g : gains) {
    ChartSpec c = time_chart(g.title, g.unit, t, sync);
    // Shared tuners give valve 2 valve 1's gains sample for sample: one line says so.
    const bool shared = g.v2 && cols.has(g.v1) && cols.has(g.v2) && cols.same(g.v1, g.v2);
    if (cols.has(g.v1)) c.series.push_back({shared ? "valves 1 and 2 (shared)" : g.v2 ? "valve 1" : g.v1, cols.get(g.v1), palette_color(0)});
    if (g.v2 && cols.has(g.v2) && !shared) c.series.push_back({"valve 2", cols.get(g.v2), palette_color(1), true});
    if (shared) cols.mark_plotted(g.v2);
    if (c.series.empty()) continue;
    page.add_chart(c);
    any = true;
  }
  if (!any) page.body() += "<p class=\"pf-meta\">No adapted gains in the samples (a fixed-gain controller, or none).</p>\n";
}

void add_force_charts(Page& page, RunColumns& cols, const db::RigLog& log, int t, const std::string& sync) {
  ChartSpec force = time_chart("Contact force: reference and measured", "N", t, sync);
  if (cols.present("f_ref")) force.series.push_back({"reference f_ref", cols.get("f_ref"), "#222222", true});
  force.series.push_back({"measured f", cols.get("f"), palette_color(0)});  // required: plotted even if 0
  if (cols.has("f_filt")) force.series.push_back({"filtered f_filt", cols.get("f_filt"), palette_color(3)});
  page.add_chart(force);
  if (!cols.present("f_ref")) {
    page.body() += "<p class=\"pf-meta\">No reference column f_ref: no tracking error to show.</p>\n";
    return;
  }
  const auto& f = log.column("f");
  const auto& f_ref = log.column("f_ref");
  std::vector<double> e(f.size());
  for (std::size_t k = 0; k < f.size(); ++k) e[k] = f_ref[k] - f[k];
  ChartSpec error = time_chart("Force error e = f_ref - f", "N", t, sync);
  error.series.push_back({"e", cols.computed(e), palette_color(1)});
  if (cols.has("df")) error.series.push_back({"dF (filtered, controller)", cols.get("df"), palette_color(4)});
  page.add_chart(error);
}

}  // namespace

void add_time_series(Page& page, const RunData& run) {
  const auto& log = run.samples;
  page.body() += "<h3>Samples over time</h3>\n";
  if (log.rows() == 0) {
    page.missing(run_label(run), "No samples stored for this run.");
    return;
  }
  for (const char* required : {"t", "f"}) {
    if (!log.column_index(required)) {
      page.missing(run_label(run), std::string("Samples have no column \"") + required + "\": nothing to plot.");
      return;
    }
  }
  RunColumns cols(page, log);
  const std::string sync = "run-" + run.info.id;
  auto& b = page.body();
  b += "<p class=\"pf-meta\">" + std::to_string(log.rows()) + " samples";
  if (cols.plan().active())
    b += ", drawn as the minimum and maximum of each of " + std::to_string(cols.plan().buckets) +
         " buckets (peaks kept; every sample is in the database and in <code>pneuforce runs export</code>)";
  b += "; the cursor is shared by the charts of this run.</p>\n";
  const int t = cols.get("t");
  add_force_charts(page, cols, log, t, sync);

  ChartSpec valves = time_chart("Valve commands", "normalized command", t, sync);
  for (const char* u : {"u1", "u2"})
    if (cols.present(u)) valves.series.push_back({u, cols.get(u), u[1] == '1' ? palette_color(0) : palette_color(1)});
  if (!valves.series.empty()) page.add_chart(valves);

  if (cols.has("s")) {
    ChartSpec sliding = time_chart("Sliding variable s = c1*IdF + dF", "N", t, sync);
    sliding.series.push_back({"s", cols.get("s"), palette_color(4)});
    page.add_chart(sliding);
  } else {
    b += "<p class=\"pf-meta\">No sliding variable s in the samples (not a sliding-mode controller, or an experiment).</p>\n";
  }
  add_gain_charts(page, cols, t, sync);

  ChartSpec pressures = time_chart("Chamber pressures", "kPa (absolute)", t, sync);
  for (const char* p : {"p1", "p2", "ps"})
    if (cols.present(p)) pressures.series.push_back({p, cols.get(p, 1e-3), palette_color(pressures.series.size())});
  if (!pressures.series.empty()) page.add_chart(pressures);
  if (cols.present("x")) {
    ChartSpec position = time_chart("Piston position", "mm", t, sync);
    position.series.push_back({"x", cols.get("x", 1e3), palette_color(2)});
    page.add_chart(position);
  }
  std::vector<std::string> others;
  for (const auto& c : log.columns)
    if (std::find(cols.used().begin(), cols.used().end(), c) == cols.used().end()) others.push_back(c);
  if (!others.empty()) {
    std::string list;
    for (const auto& o : others) list += (list.empty() ? "" : ", ") + o;
    b += "<p class=\"pf-meta\">Also stored, not plotted (or zero throughout): " + escape_html(list) + ".</p>\n";
  }
}

}  // namespace pneuforce::reports
