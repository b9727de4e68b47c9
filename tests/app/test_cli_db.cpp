// The database commands from the command line, on a real file: import, runs list, show,
// compare, export, lineage and delete, with their exit codes and --json output.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pneuforce/db/store.hpp"

namespace {

struct Result {
  int exit_code = -1;
  std::string out;  // stdout; stderr goes to err
  std::string err;
};

class CliDbTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (std::filesystem::temp_directory_path() / "pneuforce-cli-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
    db_ = (dir_ / "runs.db").string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  Result run(const std::string& args) const {
    const std::string err_path = file("stderr.txt");
    const std::string cmd = std::string(PNEUFORCE_BIN) + " " + args + " --db " + db_ + " 2>" + err_path;
    Result r;
    FILE* pipe = popen(cmd.c_str(), "r");
    std::array<char, 4096> buf{};
    std::size_t n;
    while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
    const int status = pclose(pipe);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream e(err_path);
    std::ostringstream s;
    s << e.rdbuf();
    r.err = s.str();
    return r;
  }

  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name)) << text;
    return file(name);
  }

  static std::string bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }

  std::filesystem::path dir_;
  std::string db_;
};

const char* kLog =
    "# pneuforce rig log 1\n# rig: bench-1\n# sample_period_s: 0.001\n# operator: ada\n"
    "t,u1,u2,p1,p2,x,f,f_ref,valve_temp\n"
    "0,0,0,334231.2,300000,0.045,50,50,301.5\n"
    "0.001,0.013,-0.013,334400,299870,0.045,50.1,50,301.5\n"
    "0.002,0.02,-0.02,334500,299800,0.045,50.2,50,301.5\n";

TEST_F(CliDbTest, ImportListShowExportRoundTrip) {
  const std::string log = write("bench.csv", kLog);
  const Result imported = run("import " + log + " --json");
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  const auto doc = nlohmann::json::parse(imported.out);
  const std::string id = doc.at(0).at("id");
  EXPECT_EQ(doc.at(0).at("rows"), 3);

  const auto listed = nlohmann::json::parse(run("runs list --kind experiment --json").out);
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed.at(0).at("id"), id);
  EXPECT_EQ(listed.at(0).at("status"), "finished");
  EXPECT_TRUE(nlohmann::json::parse(run("runs list --kind simulation --json").out).empty());

  const auto shown = nlohmann::json::parse(run("runs show " + id.substr(0, 5) + " --json").out);
  EXPECT_EQ(shown.at("samples"), 3);
  EXPECT_EQ(shown.at("config").at("metadata").at("operator"), "ada");

  const Result exported = run("runs export " + id + " --out " + file("back.csv"));
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  EXPECT_EQ(bytes(file("back.csv")), kLog);
}

TEST_F(CliDbTest, BadLogIsRefusedWithItsPositionAndTheDatabaseUnchanged) {
  ASSERT_EQ(run("import " + write("good.csv", kLog)).exit_code, 0);
  const std::string before = bytes(db_);
  std::string bad = kLog;
  bad.replace(bad.find("0.002,0.02"), 10, "0.002,1.70");  // command outside [-1.05, 1.05]
  const Result r = run("import " + write("bad.csv", bad));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("bad.csv:8:7: column 'u1'"), std::string::npos) << r.err;
  EXPECT_EQ(bytes(db_), before);
  EXPECT_EQ(nlohmann::json::parse(run("runs list --json").out).size(), 1u);
}

// A count that is not a whole number in its range is refused in one line that names the option
// and what it expects, before anything runs or is stored.
TEST_F(CliDbTest, CountsOutOfRangeAreRefusedInOneLineBeforeAnythingIsStored) {
  const std::pair<const char*, const char*> cases[] = {
      {"demo --budget -5", "--budget: expected a whole number >= 0, got -5"},
      {"demo --budget 1.5", "--budget: expected a whole number >= 0, got 1.5"},
      {"tune --plant p.toml --restarts 0", "--restarts: expected a whole number >= 1, got 0"}};
  for (const auto& [args, message] : cases) {
    const Result r = run(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(db_)) << args;
  }
}

TEST_F(CliDbTest, CompareLineageAndDeleteOnDerivedRuns) {
  std::string experiment, ident;
  {
    auto store = pneuforce::db::Store::open(db_);
    experiment = store->import_rig_log(pneuforce::db::rig_log_from_string(kLog, "log.csv"),
                                       {pneuforce::db::RunKind::experiment, "bench", "{}", {}, ""});
    ident = store->create_run({pneuforce::db::RunKind::identification, "ident", R"({"solver":"ceres"})", {}, ""});
    store->add_lineage(ident, {{experiment, "estimation"}});
    store->add_metrics(ident, {{"", "cost", 1.5}});
    store->finish_run(ident, pneuforce::db::RunStatus::finished);
  }
  const auto cmp = nlohmann::json::parse(run("runs compare " + experiment + " " + ident + " --only-diff --json").out);
  bool saw_kind = false;
  for (const auto& row : cmp.at("rows")) {
    EXPECT_TRUE(row.at("differs").get<bool>());
    saw_kind |= row.at("key") == "kind";
  }
  EXPECT_TRUE(saw_kind);

  const auto chain = nlohmann::json::parse(run("runs lineage " + ident + " --json").out);
  ASSERT_EQ(chain.size(), 2u);
  EXPECT_EQ(chain.at(1).at("id"), experiment);
  EXPECT_EQ(chain.at(1).at("role"), "estimation");

  const Result refused = run("runs delete " + experiment);
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find(ident), std::string::npos) << refused.err;
  EXPECT_EQ(run("runs delete " + experiment + " --force").exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(run("runs list --json").out).size(), 1u);
  EXPECT_EQ(run("runs show " + experiment).exit_code, 1);
}

TEST_F(CliDbTest, SimulateStoresARunWithMetricsAndSamples) {
  const Result r = run("simulate --controller pi --scenario cycloid");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("stored as run"), std::string::npos) << r.err;
  const auto listed = nlohmann::json::parse(run("runs list --kind simulation --json").out);
  ASSERT_EQ(listed.size(), 1u);
  const auto shown =
      nlohmann::json::parse(run("runs show " + listed.at(0).at("id").get<std::string>() + " --json").out);
  EXPECT_EQ(shown.at("status"), "finished");
  EXPECT_GT(shown.at("samples").get<int>(), 1000);
  EXPECT_FALSE(shown.at("metrics").empty());
  EXPECT_EQ(shown.at("metrics").at(0).at("scenario"), "cycloid");
}

}  // namespace
