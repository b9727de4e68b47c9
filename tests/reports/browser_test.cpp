// Opens generated reports in headless Chromium from disk and checks, from the dumped DOM and
// the browser's console log, that every chart was drawn and no script failed. Keeps the page
// and a screenshot under the build directory (paths printed) as test artefacts.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>

#include "browser.hpp"
#include "fixtures.hpp"
#include "pneuforce/reports/report.hpp"

namespace pneuforce::reports {
namespace {

namespace fs = std::filesystem;

using namespace pneuforce::testing;

// Every kind of run in one page, a hostile run name included: what the demo's report holds.
std::vector<RunData> every_kind_of_run() {
  auto smfc = testing::make_closed_loop_run("si0001", db::RunKind::simulation, 10001, true, 0.6);
  smfc.info.name = "smfc </script><script>window.pfFail('injected')</script>";
  auto pi = testing::make_closed_loop_run("de0001", db::RunKind::deployment, 10001, false, 1.0);
  return {smfc, pi, testing::make_identification_run("id0001", 5000), testing::make_tuning_run("tu0001", 150)};
}

class Browser : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(chromium_path()))
      FAIL() << "chromium not found at " << chromium_path()
             << ": install it (apt-get install -y chromium; scripts/test.sh does) or set PNEUFORCE_CHROMIUM";
  }
};

// What a good page shows in the dumped DOM and the console log.
void expect_rendered(const BrowserRun& run, const ReportSummary& summary) {
  const PageStatus status = status_of(run.dom);
  EXPECT_EQ(status.status, "ok") << status.text;
  EXPECT_EQ(status.expected, static_cast<long>(summary.charts));
  EXPECT_EQ(status.drawn, static_cast<long>(summary.charts));
  // uPlot draws each chart on one canvas.
  EXPECT_EQ(count(run.dom, "<canvas"), summary.charts);
  EXPECT_EQ(console_lines(run.log), "");
  EXPECT_NE(run.dom.find("[ok]</title>"), std::string::npos);
}

TEST_F(Browser, EveryChartRendersWithoutScriptErrors) {
  const fs::path page = artefact_dir() / "report-every-kind.html";
  ReportOptions options;
  options.generated_at = "2026-12-13T09:00:00Z (browser test)";
  const ReportSummary summary = write_html_report(every_kind_of_run(), options, page.string());
  ASSERT_GT(summary.charts, 30u);
  const BrowserRun run = open_in_chromium(page, "--dump-dom");
  ASSERT_EQ(run.exit_code, 0) << run.log;
  expect_rendered(run, summary);
  std::cout << "report: " << page.string() << "\n";
}

// The demo's page opens with the summary: it is the first section of the page, and its six
// small multiples (the paper's figures) are drawn like every other chart.
TEST_F(Browser, SummaryComesFirstAndItsFiguresDraw) {
  const fs::path page = artefact_dir() / "report-chain.html";
  const ReportSummary summary =
      write_html_report(testing::make_chain({{"sine-high", 2.0}}, {"sine-1hz-p1.5"}, 1.5, 5000), ReportOptions{}, page.string());
  const BrowserRun run = open_in_chromium(page, "--dump-dom");
  ASSERT_EQ(run.exit_code, 0) << run.log;
  expect_rendered(run, summary);
  const auto main = run.dom.find("<main>");
  const auto first_section = run.dom.find("<section", main);
  ASSERT_NE(first_section, std::string::npos);
  const std::string first_tag = run.dom.substr(first_section, run.dom.find('>', first_section) - first_section);
  EXPECT_NE(first_tag.find("id=\"pf-summary\""), std::string::npos) << "the first section is " << first_tag;
  const auto contents = run.dom.find("class=\"pf-contents\"");
  ASSERT_NE(contents, std::string::npos);
  const std::string summary_dom = run.dom.substr(first_section, contents - first_section);
  EXPECT_NE(summary_dom.find("Best on the 6 reference cases: SMFC tuned in tu0001"), std::string::npos);
  EXPECT_NE(summary_dom.find("held-out cases (1)"), std::string::npos);
  EXPECT_EQ(count(summary_dom, "<canvas"), 6u);  // cycloid, sine-low, sine-high at 0 and 3 kg
  // The runs table folds away and comes after the summary; no run section comes before it.
  EXPECT_EQ(run.dom.find("id=\"run-"), run.dom.find("id=\"run-", contents));
}

TEST_F(Browser, ScreenshotIsKept) {
  const fs::path page = artefact_dir() / "report-screenshot.html";
  // The first screen of the demo's kind of page: the summary.
  const ReportSummary summary =
      write_html_report(testing::make_chain({{"sine-high", 2.0}}, {}, 1.0, 5000), ReportOptions{}, page.string());
  const fs::path png = artefact_dir() / "report-screenshot.png";
  fs::remove(png);
  const BrowserRun run =
      open_in_chromium(page, "--dump-dom --hide-scrollbars --window-size=1400,1000 --screenshot='" + png.string() + "'");
  ASSERT_EQ(run.exit_code, 0) << run.log;
  expect_rendered(run, summary);
  ASSERT_TRUE(fs::exists(png)) << run.log;
  const std::string bytes = read_file(png);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  // A blank or error page compresses to a few kB; a screen of tables and charts does not.
  EXPECT_GT(bytes.size(), 60000u);
  std::cout << "screenshot: " << png.string() << "\n";
}

// The check itself can fail: a page whose data does not parse is reported as an error.
TEST_F(Browser, BrokenPageIsReportedAsAnError) {
  std::string html = build_html_report({testing::make_closed_loop_run("si0002", db::RunKind::simulation, 100, false, 1.0)},
                                       ReportOptions{});
  const auto at = html.find("id=\"pf-data\">[");
  ASSERT_NE(at, std::string::npos);
  html.insert(at + 14, "oops,");
  const fs::path page = artefact_dir() / "report-broken.html";
  std::ofstream(page) << html;
  const BrowserRun run = open_in_chromium(page, "--dump-dom");
  ASSERT_EQ(run.exit_code, 0) << run.log;
  const PageStatus status = status_of(run.dom);
  EXPECT_EQ(status.status, "error");
  EXPECT_NE(status.text.find("Script error"), std::string::npos) << status.text;
  EXPECT_EQ(count(run.dom, "<canvas"), 0u);
  EXPECT_NE(console_lines(run.log), "");
}

}  // namespace
}  // namespace pneuforce::reports
