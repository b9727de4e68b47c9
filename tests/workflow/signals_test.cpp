// Stop signals on a real deployment in a child process: SIGTERM ends the run safely with every
// sample stored; SIGKILL loses at most the last ~100 ms (the writer commits that often).
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <thread>

#include "../rig/deploy_test_util.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/workflow/deploy.hpp"

namespace pneuforce::rig {
namespace {

using Clock = std::chrono::steady_clock;

// "2026-12-13T08:59:01.123456Z" (the deployment's loop_started_at tag) as a system_clock time.
std::chrono::system_clock::time_point wall_time(const std::string& iso) {
  std::tm tm{};
  int us = 0;
  std::sscanf(iso.c_str(), "%d-%d-%dT%d:%d:%d.%dZ", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour, &tm.tm_min,
              &tm.tm_sec, &us);
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return std::chrono::system_clock::from_time_t(timegm(&tm)) + std::chrono::microseconds(us);
}

// Forks a child that deploys PI on sine-high in real time (6 s) into the database at `path`.
// Without SCHED_FIFO a loaded test machine can overrun many periods in a row; the overrun trip
// is off here so that the signal is what ends the run.
pid_t start_deployment(const std::string& path, const std::string& rig_config) {
  const pid_t child = fork();
  if (child != 0) return child;
  int code = 4;
  try {
    auto store = db::Store::open(path);
    workflow::DeployRequest o;
    o.controller = "pi";
    o.scenarios = {"sine-high"};
    o.rig.pace = Pace::realtime;
    o.rig.realtime_scheduling = false;
    o.rig.rig_config = rig_config;
    const auto out = workflow::deploy(o, *store, nullptr);
    code = out.size() == 1 && out[0].status == db::RunStatus::aborted && out[0].end == DeployEnd::interrupted ? 0 : 3;
    if (code) std::fprintf(stderr, "deployment in the child ended: %s\n", out[0].failure.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "deployment in the child failed: %s\n", e.what());
  }
  _exit(code);
}

// Waits until the child's run has committed more than `min_rows` samples; returns its id.
std::string wait_for_samples(const std::string& path, std::size_t min_rows = 0) {
  const auto give_up = Clock::now() + std::chrono::seconds(20);
  while (Clock::now() < give_up) {
    auto store = db::Store::open(path);
    const auto runs = store->list_runs({});
    if (!runs.empty() && store->samples(runs.front().id).rows() > min_rows) return runs.front().id;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return "";
}

TEST(DeploySignals, SigtermMidRunGoesSafeAndKeepsEverySample) {
  testing::TempDir dir;
  const std::string path = dir.path("runs.db");
  db::Store::open(path);  // schema first, so that parent and child never race to create it
  const pid_t child = start_deployment(path, dir.write("rig.toml", "[limits]\nmax_consecutive_overruns = 0\n"));
  ASSERT_GT(child, 0);
  // Mid-run: more than 100 periods stored (a loaded machine may take longer to get there, so the
  // test waits for the samples rather than for a fixed time, which made it flaky at load 13).
  const std::string id = wait_for_samples(path, 100);
  ASSERT_FALSE(id.empty());
  ASSERT_EQ(kill(child, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the child's deployment did not end aborted";

  auto store = db::Store::open(path);
  const auto run = store->find_run(id);
  ASSERT_TRUE(run);
  EXPECT_EQ(run->status, db::RunStatus::aborted);
  EXPECT_EQ(run->status_reason.rfind("SIGTERM", 0), 0u) << run->status_reason;
  const db::RigLog log = store->samples(id);
  ASSERT_GT(log.rows(), 100u);  // every period committed before SIGTERM, and those after it
  EXPECT_LT(log.rows(), 6000u);
  // Every period the loop ran is stored (none lost to SIGTERM), the last one with the valves safe.
  double periods = -1.0;
  for (const auto& m : store->metrics(id))
    if (m.key == "periods") periods = m.value;
  EXPECT_EQ(periods, static_cast<double>(log.rows()));
  const auto& t = log.column("t");
  for (std::size_t i = 1; i < t.size(); ++i) ASSERT_GT(t[i], t[i - 1]);
  EXPECT_EQ(log.column("u1").back(), 0.0);
  EXPECT_EQ(log.column("u2").back(), 0.0);
  char expected[64];
  std::snprintf(expected, sizeof expected, "at t = %.3f s", t.back());
  EXPECT_NE(run->status_reason.find(expected), std::string::npos) << run->status_reason;
}

TEST(DeploySignals, SigkillLosesAtMostTheLastHundredMilliseconds) {
  testing::TempDir dir;
  const std::string path = dir.path("runs.db");
  db::Store::open(path);
  const pid_t child = start_deployment(path, dir.write("rig.toml", "[limits]\nmax_consecutive_overruns = 0\n"));
  ASSERT_GT(child, 0);
  const std::string id = wait_for_samples(path);
  ASSERT_FALSE(id.empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  ASSERT_EQ(kill(child, SIGKILL), 0);
  const auto killed = std::chrono::system_clock::now();
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child exited with " << WEXITSTATUS(status);

  auto store = db::Store::open(path);  // marks the dead process's run aborted
  const auto run = store->find_run(id);
  ASSERT_TRUE(run);
  EXPECT_EQ(run->status, db::RunStatus::aborted);
  const db::RigLog log = store->samples(id);
  ASSERT_GT(log.rows(), 0u);
  // The loop's first period comes one period after the loop_started_at tag, so its time when
  // killed is at most killed - loop_started_at: minus the last stored t, an upper bound on the loss.
  std::string started;
  for (const auto& [key, value] : store->tags(id))
    if (key == "loop_started_at") started = value;
  ASSERT_FALSE(started.empty());
  const double since_created_s = std::chrono::duration<double>(killed - wall_time(started)).count();
  const double lost_s = since_created_s - log.column("t").back();
  std::printf("SIGKILL: at most %.1f ms of samples not stored\n", lost_s * 1e3);
  EXPECT_LT(lost_s, 0.1 + 0.03) << "stored up to t = " << log.column("t").back() << " s of <= " << since_created_s
                                << " s";
}

}  // namespace
}  // namespace pneuforce::rig
