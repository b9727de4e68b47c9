// The HTML builder on in-memory runs: every section is there, text is escaped, long traces
// go in at full rate, and what a run lacks is said rather than failed on.
#include <gtest/gtest.h>

#include <algorithm>
#include <regex>

#include <nlohmann/json.hpp>

#include "fixtures.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/reports/report.hpp"

namespace pneuforce::reports {
namespace {

using testing::make_closed_loop_run;

std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto pos = text.find(needle); pos != std::string::npos; pos = text.find(needle, pos + needle.size())) ++n;
  return n;
}

std::string chart_titles(const std::string& html) {
  // The chart specifications are one JSON array; their titles tell which charts exist.
  const auto start = html.find("id=\"pf-charts\">");
  return html.substr(start, html.find("</script>", start) - start);
}

TEST(Report, SimulationRunHasTheFigureChartsAndMetrics) {
  ReportSummary summary;
  const auto html = build_html_report({make_closed_loop_run("si0001", db::RunKind::simulation, 10001, true, 1.0)},
                                      ReportOptions{}, &summary);
  const auto charts = chart_titles(html);
  for (const char* title : {"Contact force: reference and measured", "Force error e = f_ref - f", "Valve commands",
                            "Sliding variable s", "Adapted gain c1", "Adapted gain alpha_i1", "Adapted gain alpha_i2",
                            "Adapted gain Lambda_i", "Chamber pressures", "Piston position"})
    EXPECT_NE(charts.find(title), std::string::npos) << title;
  EXPECT_EQ(summary.charts, 10u);
  EXPECT_EQ(count(html, "class=\"pf-chart\""), summary.charts);
  EXPECT_EQ(summary.runs, 1u);
  EXPECT_TRUE(summary.notes.empty()) << summary.full();
  // Metrics table: a row per scenario of the six.
  for (const char* s : {"cycloid", "sine-low", "sine-high-p3"}) EXPECT_NE(html.find(">" + std::string(s) + "<"), std::string::npos);
  EXPECT_NE(html.find("<th>rmse_n</th>"), std::string::npos);
  EXPECT_NE(html.find("<th>air_g</th>"), std::string::npos);
}

TEST(Report, TracesWithinTheLimitGoInWhole) {
  const std::size_t rows = 12000;
  auto run = make_closed_loop_run("si0002", db::RunKind::deployment, rows, false, 1.0);
  ReportOptions options;
  options.max_points_per_trace = rows;
  const auto html = build_html_report({run}, options);
  const auto data_start = html.find("id=\"pf-data\">[");
  ASSERT_NE(data_start, std::string::npos);
  // The time column is the first array: all 12000 values, the last one 11.999 s.
  const auto first_end = html.find(']', data_start);
  const std::string t = html.substr(data_start, first_end - data_start);
  EXPECT_EQ(count(t, ","), rows - 1);
  EXPECT_NE(t.find(",11.999"), std::string::npos);
}

TEST(Report, LongTracesAreDecimatedToTheLimit) {
  ReportOptions options;
  options.max_points_per_trace = 1000;
  const auto html = build_html_report({make_closed_loop_run("si0003", db::RunKind::simulation, 10001, false, 1.0)}, options);
  const auto data_start = html.find("id=\"pf-data\">[");
  const std::string t = html.substr(data_start, html.find(']', data_start) - data_start);
  // 500 buckets, each drawn by its first and last time.
  EXPECT_EQ(count(t, ",") + 1, 1000u);
  EXPECT_NE(t.find("[0,0.019,0.02,"), std::string::npos) << t.substr(0, 40);
  EXPECT_EQ(t.substr(t.size() - 3), ",10");  // the last sample's time stays the last point
  EXPECT_NE(html.find("drawn as the minimum and maximum of each of 500 buckets"), std::string::npos);
}

TEST(Report, DefaultTracesAreOnePointPairPerPixel) {
  // 10 s at 1 kHz: 1200 buckets (2400 points), the widest chart's plot width in pixels.
  const auto html = build_html_report({make_closed_loop_run("si0004", db::RunKind::simulation, 10001, false, 1.0)}, ReportOptions{});
  const auto data_start = html.find("id=\"pf-data\">[");
  const std::string t = html.substr(data_start, html.find(']', data_start) - data_start);
  EXPECT_EQ(count(t, ",") + 1, 2400u);
}

TEST(Report, PiRunSaysItHasNoAdaptedGains) {
  ReportSummary summary;
  const auto html = build_html_report({make_closed_loop_run("pi0001", db::RunKind::deployment, 500, false, 1.0)},
                                      ReportOptions{}, &summary);
  EXPECT_EQ(chart_titles(html).find("Adapted gain"), std::string::npos);
  EXPECT_NE(html.find("No adapted gains in the samples"), std::string::npos);
  EXPECT_EQ(summary.charts, 6u);
}

TEST(Report, RunWithoutSamplesOrMetricsSaysSo) {
  RunData run;
  run.info.id = "em0001";
  run.info.kind = db::RunKind::deployment;
  ReportSummary summary;
  const auto html = build_html_report({run}, ReportOptions{}, &summary);
  EXPECT_EQ(summary.charts, 0u);
  EXPECT_NE(html.find("No samples stored for this run."), std::string::npos);
  EXPECT_NE(html.find("No metrics stored for this run."), std::string::npos);
  ASSERT_EQ(summary.notes.size(), 2u);
  EXPECT_EQ(summary.notes[0].rfind("em0001: ", 0), 0u);
}

TEST(Report, ExperimentWithoutReferencePlotsForceAndCommands) {
  auto run = make_closed_loop_run("ex0001", db::RunKind::experiment, 300, false, 1.0);
  db::RigLog bare;
  for (const char* c : {"t", "u1", "u2", "p1", "p2", "x", "f"}) bare.add_column(c) = run.samples.column(c);
  run.samples = bare;
  run.metrics.clear();
  ReportSummary summary;
  const auto html = build_html_report({run}, ReportOptions{}, &summary);
  EXPECT_NE(html.find("No reference column f_ref"), std::string::npos);
  EXPECT_EQ(chart_titles(html).find("Force error"), std::string::npos);
  EXPECT_EQ(summary.charts, 4u);  // force, valves, pressures, position
}

TEST(Report, IdentificationShowsParametersCorrelationAndChannels) {
  ReportSummary summary;
  const auto html = build_html_report({testing::make_identification_run("id0001", 2000)}, ReportOptions{}, &summary);
  EXPECT_EQ(summary.heat_maps, 1u);
  EXPECT_EQ(summary.charts, 8u);  // 2 logs x 2 channels x (fit, residual)
  EXPECT_NE(html.find("stiffness_npm"), std::string::npos);
  // contact_m has no interval in identification.json: 1.96 sigma of 0.0402 +- 2e-5.
  EXPECT_NE(html.find("[0.04016, 0.04024]"), std::string::npos);
  EXPECT_NE(html.find("at upper bound"), std::string::npos);
  EXPECT_NE(html.find(">0.85</td>"), std::string::npos);
  EXPECT_NE(chart_titles(html).find("Residual f (measured - simulated)"), std::string::npos);
  EXPECT_NE(html.find("<th>fit p1 (%)</th>"), std::string::npos);
  // steps: fit f 95.2, no p1, no rms; its free run diverged.
  EXPECT_NE(html.find(">steps</td><td class=\"pf-text\">validation</td><td>95.2</td><td>-</td><td>-</td><td>-</td>"
                      "<td class=\"pf-text\">diverged</td>"),
            std::string::npos);
  // The correlation comes from the stored covariance.
  EXPECT_NE(html.find(">-0.7</td>"), std::string::npos);
  // identify's own interval, start value and "undetermined" flag.
  EXPECT_NE(html.find("<td>9000</td><td>10250</td>"), std::string::npos);
  EXPECT_NE(html.find("[10180, 10320]"), std::string::npos);
  EXPECT_NE(html.find("not determined by the data"), std::string::npos);
  EXPECT_NE(html.find("Function tolerance reached."), std::string::npos);
  EXPECT_NE(html.find("<td class=\"pf-text\">f</td><td>0.02</td><td>1.1</td><td>4.2</td><td>0.1</td>"), std::string::npos);
  EXPECT_TRUE(summary.notes.empty()) << summary.full();
}

// Other writers may give the correlation itself and channels as a list.
TEST(Report, IdentificationAlternativeForms) {
  auto run = testing::make_identification_run("id0003", 20);
  auto doc = nlohmann::json::parse(run.artifacts[0].content);
  doc.erase("covariance");
  doc["correlation"] = {{"names", {"a", "b"}}, {"matrix", {{1.0, 0.33}, {0.33, 1.0}}}};
  doc["fits"] = {{{"name", "log1"}, {"channels", {{{"channel", "x"}, {"fit_percent", 88.0}}}}}};
  doc["logs"][0].erase("t");
  doc["logs"][0]["sample_period_s"] = 0.002;
  run.artifacts[0].content = doc.dump();
  ReportSummary summary;
  const auto html = build_html_report({run}, ReportOptions{}, &summary);
  EXPECT_NE(html.find(">0.33</td>"), std::string::npos);
  EXPECT_NE(html.find(">log1</td><td class=\"pf-text\"></td><td>88</td>"), std::string::npos);
  EXPECT_NE(html.find("[0,0.002,0.004"), std::string::npos);
  EXPECT_EQ(summary.heat_maps, 1u);
  EXPECT_TRUE(summary.notes.empty()) << summary.full();
  // Without traces: the tables stay, the charts are said to be missing.
  doc.erase("logs");
  run.artifacts[0].content = doc.dump();
  build_html_report({run}, ReportOptions{}, &summary);
  EXPECT_EQ(summary.charts, 0u);
  EXPECT_NE(summary.full().find("holds no per-log traces"), std::string::npos);
}

TEST(Report, IdentificationWithoutArtifactKeepsParameterTable) {
  auto run = testing::make_identification_run("id0002", 10);
  run.artifacts.clear();
  ReportSummary summary;
  const auto html = build_html_report({run}, ReportOptions{}, &summary);
  EXPECT_NE(html.find("No artifact &quot;identification.json&quot; in this run."), std::string::npos);
  EXPECT_NE(html.find("stiffness_npm"), std::string::npos);
  EXPECT_EQ(summary.charts, 0u);
  run.artifacts = {{"identification.json", "application/json", "{not json"}};
  const auto broken = build_html_report({run}, ReportOptions{});
  EXPECT_NE(broken.find("is not valid JSON"), std::string::npos);
}

TEST(Report, TuningShowsHistoryMembershipAndGainRanges) {
  ReportSummary summary;
  const auto html = build_html_report({testing::make_tuning_run("tu0001", 120)}, ReportOptions{}, &summary);
  const auto charts = chart_titles(html);
  EXPECT_NE(charts.find("Cost per evaluation and best so far"), std::string::npos);
  EXPECT_NE(charts.find("valve1.alpha2: input sets"), std::string::npos);
  EXPECT_NE(charts.find("Large (before)"), std::string::npos);
  EXPECT_NE(charts.find("Large (after)"), std::string::npos);
  EXPECT_EQ(summary.charts, 1u + 4u * 2u);
  // gain_max went from 1 to 1.4 in every system, and is marked as changed.
  EXPECT_NE(html.find("<td class=\"pf-text\">valve1.lambda</td><td>0 &rarr; 0</td><td class=\"pf-best\">1 &rarr; 1.4</td>"),
            std::string::npos);
  // The search's stages, and the start controller against the tuned one per scenario.
  EXPECT_NE(html.find("<td class=\"pf-text\">LN_BOBYQA</td>"), std::string::npos);
  EXPECT_NE(html.find("<h3>Start against tuned controller</h3>"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"pf-text\">cycloid</td><td class=\"pf-best\">2 &rarr; 1.2</td>"), std::string::npos);
  // Costs from 101 down to about 1: a log axis.
  EXPECT_NE(charts.find("\"log_y\":true"), std::string::npos);
  EXPECT_TRUE(summary.notes.empty()) << summary.full();
}

// Older or other tools write the history as a list of evaluations.
TEST(Report, TuningHistoryAsAListOfEvaluations) {
  auto run = testing::make_tuning_run("tu0003", 0);
  run.artifacts[0].content = R"([{"evaluation": 1, "cost": 5.0}, {"evaluation": 2, "cost": 7.0}, {"evaluation": 3, "cost": 2.0}])";
  const auto html = build_html_report({run}, ReportOptions{});
  // Best so far follows from the costs: 5, 5, 2.
  EXPECT_NE(html.find("[5,5,2]"), std::string::npos);
  EXPECT_NE(html.find("3 evaluations; best cost 2."), std::string::npos);
}

TEST(Report, TuningWithoutArtifactsSaysWhatIsMissing) {
  auto run = testing::make_tuning_run("tu0002", 5);
  run.artifacts.erase(run.artifacts.begin());  // history
  run.artifacts.erase(run.artifacts.begin());  // start controller
  ReportSummary summary;
  build_html_report({run}, ReportOptions{}, &summary);
  const auto notes = summary.full();
  EXPECT_NE(notes.find("No artifact \"history.json\""), std::string::npos) << notes;
  EXPECT_NE(notes.find("No start controller TOML"), std::string::npos) << notes;
  EXPECT_EQ(summary.charts, 8u);  // the tuned controller's partitions alone
}

TEST(Report, ComparisonMarksTheBestOfEachRow) {
  auto good = make_closed_loop_run("de0001", db::RunKind::deployment, 100, true, 0.5);
  auto bad = make_closed_loop_run("de0002", db::RunKind::deployment, 100, false, 1.0);
  ReportSummary summary;
  const auto html = build_html_report({bad, good}, ReportOptions{}, &summary);
  EXPECT_NE(html.find("Comparison of 2 runs"), std::string::npos);
  // rmse_n of cycloid: 2.0 (bad) against 1.0 (good): good is best, -50 % from the first run.
  EXPECT_NE(html.find("<td class=\"pf-worst\">2</td><td class=\"pf-best\">1<span class=\"pf-diff\">-50.0%</span></td>"),
            std::string::npos);
  // tv_per_s is equal in both: no row marking.
  EXPECT_NE(html.find("<td>3</td><td>3<span class=\"pf-diff\">+0.0%</span></td>"), std::string::npos);
  const auto charts = chart_titles(html);
  EXPECT_NE(charts.find("rmse_n per scenario"), std::string::npos);
  EXPECT_NE(charts.find("\"bars\":true"), std::string::npos);
  EXPECT_EQ(summary.charts, 8u + 10u + 6u);  // 8 metric bar charts, the SMFC run's 10, the PI run's 6
}

// Deployments store one run per scenario: the runs of one controller share a column.
TEST(Report, PerScenarioRunsOfOneControllerShareAColumn) {
  std::vector<RunData> runs;
  const char* scenarios[] = {"cycloid", "sine-low", "sine-high"};
  for (const char* controller : {"pi", "smfc"}) {
    for (int i = 0; i < 3; ++i) {
      auto run = make_closed_loop_run(std::string(controller) + std::to_string(i), db::RunKind::deployment, 20, false, 1.0);
      run.info.name = std::string("deploy ") + controller + " " + scenarios[i] + " on reference-sim";
      run.parents = {{std::string("tune-") + controller, "controller"}};
      run.metrics = {{scenarios[i], "rmse_n", (controller[0] == 'p' ? 2.0 : 1.0) * (i + 1)},
                     {scenarios[i], "latency_p99_us", 40.0 + i}};
      runs.push_back(run);
    }
  }
  ReportSummary summary;
  const auto html = build_html_report(runs, ReportOptions{}, &summary);
  EXPECT_NE(html.find("<th>deploy pi on reference-sim (from tune-pi)<br><span class=\"pf-diff\">3 runs</span></th>"),
            std::string::npos);
  EXPECT_NE(html.find("<th>deploy smfc on reference-sim (from tune-smfc)<br>"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"pf-text\">deploy pi on reference-sim (from tune-pi)</td><td class=\"pf-text\">pi0 pi1 pi2</td>"),
            std::string::npos);
  // sine-high: PI 6, SMFC 3.
  EXPECT_NE(html.find(">sine-high</td><td class=\"pf-worst\">6</td><td class=\"pf-best\">3"), std::string::npos);
  // Timing goes to the other-metrics table, without bars.
  EXPECT_NE(html.find("<h3>Other metrics</h3>"), std::string::npos);
  EXPECT_EQ(chart_titles(html).find("latency_p99_us per scenario"), std::string::npos);
  EXPECT_NE(chart_titles(html).find("rmse_n per scenario"), std::string::npos);
  // The same controller twice on one scenario stays two columns.
  runs.push_back(runs.front());
  runs.back().info.id = "pi0again";
  const auto twice = build_html_report(runs, ReportOptions{}, &summary);
  EXPECT_NE(twice.find("<th>pi0again (deploy pi cycloid on reference-sim)</th>"), std::string::npos);
}

TEST(Report, DeploymentMetricsSplitIntoTrackingGapAndTiming) {
  auto run = make_closed_loop_run("de0009", db::RunKind::deployment, 100, false, 1.0);
  run.metrics = {{"sine-low", "rmse_n", 2.5}, {"sine-low", "max_abs_n", 7.0}, {"sine-low", "periods", 10000},
                 {"sine-low", "latency_p99_us", 41.5}, {"sine-low", "predicted_rmse_n", 2.0}, {"sine-low", "gap_rmse_n", 0.5}};
  const auto html = build_html_report({run}, ReportOptions{});
  EXPECT_NE(html.find("<h3>Sim-to-real gap</h3>"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"pf-text\">rmse_n</td><td>2</td><td>2.5</td><td>0.5</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>latency_p99_us</th>"), std::string::npos);
  EXPECT_EQ(html.find("<th>predicted_rmse_n</th>"), std::string::npos);
}

TEST(Report, DeploymentShowsTheFuzzyTunersOfItsController) {
  auto run = make_closed_loop_run("de0011", db::RunKind::deployment, 50, true, 1.0);
  run.artifacts = {{"controller.toml", "application/toml", testing::smfc_toml(0.25, 0.5, 3.0)}};
  const auto html = build_html_report({run}, ReportOptions{});
  EXPECT_NE(html.find("<h3>Controller: fuzzy gain tuners</h3>"), std::string::npos);
  EXPECT_NE(html.find("<td class=\"pf-text\">valve1.alpha2</td><td>0</td><td>3</td><td>50</td><td>0.25</td><td>0.5</td>"),
            std::string::npos);
  run.artifacts = {{"controller.toml", "application/toml", "kind = \"pi\"\n[pi]\nkp = 0.01\nki = 0.2\n"}};
  EXPECT_EQ(build_html_report({run}, ReportOptions{}).find("fuzzy gain tuners"), std::string::npos);
}

// The rig logs every internal and writes 0 where a controller computes nothing (PI).
TEST(Report, ZeroInternalsCountAsAbsent) {
  auto run = make_closed_loop_run("de0010", db::RunKind::deployment, 200, true, 1.0);
  for (const char* c : {"s", "c1", "alpha1_1", "alpha2_1", "lambda_1", "alpha1_2", "alpha2_2", "lambda_2"})
    std::fill(run.samples.add_column(c).begin(), run.samples.add_column(c).end(), 0.0);
  const auto html = build_html_report({run}, ReportOptions{});
  EXPECT_EQ(chart_titles(html).find("Adapted gain"), std::string::npos);
  EXPECT_EQ(chart_titles(html).find("Sliding variable"), std::string::npos);
  EXPECT_NE(html.find("No adapted gains in the samples"), std::string::npos);
}

TEST(Report, LineageLinksToParentsInThePage) {
  auto ident = testing::make_identification_run("id0001", 10);
  auto tune = testing::make_tuning_run("tu0001", 5);  // parent id0001 (plant)
  auto deploy = make_closed_loop_run("de0001", db::RunKind::deployment, 10, false, 1.0);  // id0001, tu0001
  const auto html = build_html_report({tune, ident}, ReportOptions{});
  EXPECT_NE(html.find("<td><a href=\"#run-id0001\">id0001</a> (plant)</td>"), std::string::npos);
  EXPECT_NE(html.find("id=\"run-id0001\""), std::string::npos);
  const auto alone = build_html_report({deploy}, ReportOptions{});
  EXPECT_NE(alone.find("<td>id0001 (plant), tu0001 (controller)</td>"), std::string::npos);
}

TEST(Report, HostileTextIsEscapedEverywhere) {
  auto run = make_closed_loop_run("x\"><b>", db::RunKind::simulation, 50, false, 1.0);
  run.info.name = "</script><script>window.pfFail('injected')</script>";
  run.info.notes = "<img src=x onerror=alert(1)>";
  run.metrics.push_back({"</script><!--", "rmse_n", 1.0});
  const auto html = build_html_report({run}, ReportOptions{});
  EXPECT_EQ(html.find("<script>window.pfFail"), std::string::npos);
  EXPECT_EQ(html.find("<img src=x"), std::string::npos);
  EXPECT_EQ(html.find("<b>"), std::string::npos);
  EXPECT_NE(html.find("&lt;/script&gt;&lt;script&gt;window.pfFail(&#39;injected&#39;)"), std::string::npos);
  // Exactly the page's own five script elements; nothing from the run ends or opens one.
  EXPECT_EQ(count(html, "<script"), 5u);
  EXPECT_EQ(count(html, "</script>"), 5u);
  EXPECT_EQ(html.find("<!--"), std::string::npos);
}

TEST(Report, PageIsSelfContained) {
  const auto html = build_html_report({make_closed_loop_run("si0009", db::RunKind::simulation, 20, true, 1.0)}, ReportOptions{});
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(std::regex_search(html, std::regex("(src|href)=\"(https?:)?//")), false);
  EXPECT_NE(html.find("uPlot (v1.6.32)"), std::string::npos);
  EXPECT_NE(html.find("var uPlot="), std::string::npos);
}

TEST(Report, RefusesNoRunsAndBadOptions) {
  EXPECT_THROW(build_html_report({}, ReportOptions{}), InputError);
  ReportOptions options;
  options.significant_digits = 1;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("significant_digits"), std::string::npos);
  EXPECT_THROW(build_html_report({make_closed_loop_run("a", db::RunKind::simulation, 5, false, 1.0)}, options), InputError);
  EXPECT_THROW(write_html_report({make_closed_loop_run("a", db::RunKind::simulation, 5, false, 1.0)}, ReportOptions{},
                                 "/nonexistent-dir/report.html"),
               InputError);
}

}  // namespace
}  // namespace pneuforce::reports
