// The summary a report opens with: controllers grouped by lineage, the headline figures over
// the reference and held-out cases, what tuning bought against the deployed start, the verdict,
// and a page that puts all of it first and stays small.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <map>

#include "../../reports/src/summary.hpp"
#include "fixtures.hpp"

namespace pneuforce::reports {
namespace {

const char* const kCases[] = {"cycloid", "sine-low", "sine-high", "cycloid-p3", "sine-low-p3", "sine-high-p3"};

RunData deployment(const std::string& id, const std::string& scenario, const std::string& tuning_id, double scale,
                   std::size_t rows = 300) {
  return testing::make_deployment_run(id, scenario, tuning_id, scale, rows);
}

std::vector<RunData> chain(const std::map<std::string, double>& tuned_scale, const std::vector<std::string>& held_out = {},
                           double held_out_tuned_scale = 1.0) {
  return testing::make_chain(tuned_scale, held_out, held_out_tuned_scale, 300);
}

TEST(Summary, GroupsDeploymentsByTheirControllersLineage) {
  const auto runs = chain({});
  const auto groups = controller_groups(runs);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].label, "SMFC tuned in tu0001");
  EXPECT_EQ(groups[0].tuning_run_id, "tu0001");
  EXPECT_EQ(groups[0].runs.size(), 6u);
  EXPECT_EQ(groups[1].label, "SMFC hand-set default");
  EXPECT_TRUE(groups[1].hand_set_default);
  EXPECT_FALSE(groups[0].hand_set_default);
}

TEST(Summary, HeadlineRanksAndMeasuresWhatTuningBoughtAgainstTheDeployedStart) {
  const auto runs = chain({});
  const auto groups = controller_groups(runs);
  const Headline h = headline(groups, runs);
  EXPECT_EQ(h.reference_cases, 6u);
  EXPECT_EQ(h.held_out_cases, 0u);
  ASSERT_EQ(h.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(h.rows[0].reference_iae->value, 6 * 5.0);   // 0.5 * 10 N s per case
  EXPECT_DOUBLE_EQ(h.rows[1].reference_iae->value, 6 * 10.0);
  EXPECT_DOUBLE_EQ(h.rows[0].reference_rmse->value, 1.0);       // mean of 1 N per case
  EXPECT_EQ(h.rows[0].reference_iae->cases, 6u);
  EXPECT_EQ(h.best_reference_iae, 0u);
  EXPECT_EQ(h.best_held_out_iae, Headline::npos);
  // The tuning's controller-start.toml is the deployed hand-set default: compared on deployments.
  ASSERT_TRUE(h.rows[0].improvement_pct);
  EXPECT_NEAR(*h.rows[0].improvement_pct, -50.0, 1e-9);
  EXPECT_NE(h.rows[0].improvement_html.find("-50.0 % vs SMFC hand-set default (deployed, 6 cases)"), std::string::npos);
  EXPECT_EQ(h.rows[1].improvement_html, "the start of SMFC tuned in tu0001");
  EXPECT_TRUE(h.lost.empty());
  const std::string v = verdict(h);
  EXPECT_NE(v.find("Best on the 6 reference cases: SMFC tuned in tu0001 (IAE 30 N s, -50.0 % against its start)."), std::string::npos) << v;
  EXPECT_NE(v.find("No held-out case in this report"), std::string::npos) << v;
}

TEST(Summary, WithoutTheStartDeployedTheTuningsOwnMetricsAreUsed) {
  auto runs = chain({});
  runs.erase(std::remove_if(runs.begin(), runs.end(), [](const RunData& r) { return r.info.id.rfind("dh", 0) == 0; }), runs.end());
  const auto groups = controller_groups(runs);
  const Headline h = headline(groups, runs);
  ASSERT_EQ(h.rows.size(), 1u);
  // make_tuning_run stores iae_ns under <case> and start:<case>.
  EXPECT_NE(h.rows[0].improvement_html.find("vs its start, on the identified model"), std::string::npos) << h.rows[0].improvement_html;
}

TEST(Summary, NamesTheCasesTheBestLostAndTheHeldOutWinner) {
  const auto runs = chain({{"sine-high", 2.0}}, {"sine-1hz-p1.5", "multisine-p1.5"}, 1.5);
  const auto groups = controller_groups(runs);
  const Headline h = headline(groups, runs);
  EXPECT_EQ(h.held_out_cases, 2u);
  EXPECT_EQ(h.best_reference_iae, 0u);
  EXPECT_EQ(h.best_held_out_iae, 1u);  // tuned 1.5x worse held out
  ASSERT_EQ(h.lost.size(), 1u);
  EXPECT_EQ(h.lost[0].scenario, "sine-high");
  EXPECT_EQ(h.lost[0].winner, "SMFC hand-set default");
  EXPECT_DOUBLE_EQ(h.rows[0].held_out_iae->value, 2 * 15.0);
  const std::string v = verdict(h);
  EXPECT_NE(v.find("It wins 5 of 6 cases by IAE and loses on sine-high (to SMFC hand-set default)."), std::string::npos) << v;
  EXPECT_NE(v.find("Held out (2 cases): best is SMFC hand-set default (IAE 20 N s)."), std::string::npos) << v;
}

TEST(Summary, PageOpensWithTheSummaryAndHeldOutColumnsOnlyWhenThereAreSome) {
  ReportSummary rs;
  const std::string html = build_html_report(chain({}), ReportOptions{}, &rs);
  const auto summary = html.find("id=\"pf-summary\"");
  const auto runs_table = html.find("class=\"pf-contents\"");
  const auto comparison = html.find("Comparison of");
  const auto first_run = html.find("class=\"pf-run\" id=\"run-");
  ASSERT_NE(summary, std::string::npos);
  EXPECT_LT(html.find("<main>"), summary);
  EXPECT_EQ(html.find("<section", html.find("<main>")), html.rfind("<section", summary));  // the first section
  EXPECT_LT(summary, runs_table);
  EXPECT_LT(runs_table, comparison);
  EXPECT_LT(comparison, first_run);
  EXPECT_NE(html.find("<details class=\"pf-contents\"><summary>The 14 runs of this report</summary>"), std::string::npos);
  EXPECT_EQ(html.find("held-out cases ("), std::string::npos);
  EXPECT_NE(html.find("reference cases (6, tuned on)"), std::string::npos);
  // The paper's six figures, best against the hand-set default.
  EXPECT_NE(html.find("Reference and force: SMFC tuned in tu0001 against SMFC hand-set default"), std::string::npos);
  EXPECT_TRUE(rs.notes.empty()) << rs.full();

  const std::string held = build_html_report(chain({}, {"sine-1hz-p1.5"}), ReportOptions{});
  EXPECT_NE(held.find("held-out cases (1)"), std::string::npos);
}

TEST(Summary, ComparisonTablesCarryNoEmptyColumnAndEachMetricOnce) {
  const std::string html = build_html_report(chain({}), ReportOptions{});
  const auto block = html.find("<h3>rmse_n</h3>");
  ASSERT_NE(block, std::string::npos);
  const std::string table = html.substr(block, html.find("</table>", block) - block);
  EXPECT_EQ(table.find("id0001"), std::string::npos) << "the identification has no rmse_n: no column";
  EXPECT_NE(table.find("tuned in tu0001"), std::string::npos);
  EXPECT_EQ(html.find("<h3>rmse_pct</h3>"), std::string::npos);
  EXPECT_NE(html.find("Not shown, as each equals another metric on every row: rmse_pct = rmse_n"), std::string::npos);
  EXPECT_EQ(html.find("<th>rmse_pct</th>"), std::string::npos);  // nor in any run's own table
}

TEST(Summary, HeldOutScoresOfTheTuningRunAreShownInTheChain) {
  auto runs = chain({});
  runs[1].metrics.push_back({"multisine-p1.5", "iae_ns", 8.0});
  runs[1].metrics.push_back({"start:multisine-p1.5", "iae_ns", 10.0});
  const std::string html = build_html_report(runs, ReportOptions{});
  EXPECT_NE(html.find("held out on the model (1 case): IAE 10 &rarr; 8 N s (-20.0 %)"), std::string::npos);
  // ... and they stay out of the in-sample figure of what tuning bought.
  const auto groups = controller_groups(runs);
  EXPECT_NEAR(*headline(groups, runs).rows[0].improvement_pct, -50.0, 1e-9);
}

TEST(Summary, ReportWithoutDeploymentsSaysSo) {
  const std::string html = build_html_report({testing::make_identification_run("id0001", 200), testing::make_tuning_run("tu0001", 20)},
                                             ReportOptions{});
  EXPECT_NE(html.find("No deployment run in this report."), std::string::npos);
  EXPECT_NE(html.find("nothing to rank"), std::string::npos);
}

TEST(Summary, ADemoSizedReportStaysUnder8MB) {
  // Four controllers on the six cases at 1 kHz, 11 s each with every internal: the demo's page.
  std::vector<RunData> runs = {testing::make_identification_run("id0001", 10000), testing::make_tuning_run("tu0001", 300)};
  int n = 0;
  for (const char* tuning : {"tu0001", "tu0002", "tu0003", ""})
    for (const char* c : kCases) {
      ++n;
      runs.push_back(deployment("dd" + std::to_string(n), c, tuning, 0.5 + 0.1 * n, 11000));
    }
  ReportSummary rs;
  build_html_report(runs, ReportOptions{}, &rs);
  EXPECT_LT(rs.bytes, 8u * 1000u * 1000u) << rs.brief();
  std::cout << "demo-sized report: " << rs.brief() << "\n";
}

}  // namespace
}  // namespace pneuforce::reports
