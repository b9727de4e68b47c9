// pneuforce report, the command: on a database holding every kind of run.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fixtures.hpp"
#include "pneuforce/reports/store_reader.hpp"

namespace pneuforce::reports {
namespace {

namespace fs = std::filesystem;

// The CLI beside this test in the build tree (build/app/pneuforce next to build/tests/).
fs::path cli_path() { return fs::read_symlink("/proc/self/exe").parent_path().parent_path() / "app" / "pneuforce"; }

struct Result {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class ReportCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(cli_path())) FAIL() << cli_path() << " is missing: build the pneuforce target first";
    dir_ = fs::temp_directory_path() /
           ("pneuforce-report-cli-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(dir_);
    db_ = dir_ / "runs.db";
    auto store = db::Store::open(db_.string());
    ident_ = testing::store_run(*store, testing::make_identification_run("unused", 400));
    tune_ = testing::store_run(*store, testing::make_tuning_run("unused", 30), {{ident_, "plant"}});
    deploy_ =
        testing::store_run(*store, testing::make_closed_loop_run("unused", db::RunKind::deployment, 3000, true, 1.0),
                           {{tune_, "controller"}});
    sim_ =
        testing::store_run(*store, testing::make_closed_loop_run("unused", db::RunKind::simulation, 3000, false, 2.0));
  }
  void TearDown() override { fs::remove_all(dir_); }

  Result pneuforce(const std::string& args) {
    const fs::path out = dir_ / "stdout", err = dir_ / "stderr";
    const std::string command =
        "'" + cli_path().string() + "' " + args + " > '" + out.string() + "' 2> '" + err.string() + "'";
    const int status = std::system(command.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
  }

  fs::path dir_, db_;
  std::string ident_, tune_, deploy_, sim_;
};

TEST_F(ReportCommand, EveryKindOfRunInOnePage) {
  const fs::path html = dir_ / "all.html";
  const auto r = pneuforce("report " + deploy_ + " " + sim_ + " " + ident_ + " " + tune_ + " --db '" + db_.string() +
                           "' --out '" + html.string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["runs"].size(), 4u);
  EXPECT_TRUE(doc["missing"].empty()) << r.out;
  // The command draws what the builder draws on the same runs.
  auto store = db::Store::open(db_.string());
  ReportSummary expected;
  build_html_report(load_runs_data(*store, {deploy_, sim_, ident_, tune_}), ReportOptions{}, &expected);
  EXPECT_EQ(doc["charts"].get<std::size_t>(), expected.charts);
  EXPECT_EQ(doc["heat_maps"].get<std::size_t>(), 1u);
  EXPECT_EQ(fs::file_size(html), doc["bytes"].get<std::size_t>());
  EXPECT_NE(r.err.find("report: read " + deploy_ + " (deployment, 3000 samples"), std::string::npos) << r.err;
}

TEST_F(ReportCommand, PrefixAndPlainOutputAndQuiet) {
  const fs::path html = dir_ / "one.html";
  const auto r =
      pneuforce("report " + ident_.substr(0, 5) + " --db '" + db_.string() + "' -o '" + html.string() + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("wrote " + html.string() + ": 1 run(s), 8 chart(s), 1 heat map(s)", 0), 0u) << r.out;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(slurp(html).find("identification run " + ident_), std::string::npos);
}

TEST_F(ReportCommand, BadInputFailsWithOneLine) {
  auto r = pneuforce("report zz99 --db '" + db_.string() + "' --out '" + (dir_ / "x.html").string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "pneuforce: error: run 'zz99': not found in the database\n");
  EXPECT_FALSE(fs::exists(dir_ / "x.html"));

  const fs::path missing = dir_ / "missing.db";
  r = pneuforce("report " + ident_ + " --db '" + missing.string() + "' --out '" + (dir_ / "x.html").string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no such database"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(missing));  // a report creates no database

  r = pneuforce("report " + ident_ + " --db '" + db_.string() + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;

  r = pneuforce("report " + ident_ + " --db '" + db_.string() + "' --out /nonexistent-dir/r.html");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent-dir/r.html: cannot open for writing"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pneuforce::reports
