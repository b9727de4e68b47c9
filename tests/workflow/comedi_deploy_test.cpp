// pneuforce deploy --rig comedi through workflow/ against the stand-in comedilib
// (tests/support/fake_comedi): a dry run, a refused card, and a real-time deployment whose loop
// runs under SCHED_FIFO with memory locked where the process may. Moved here from tests/rig with
// deploy's storage; test_workflow links the stand-in ahead of libcomedi.
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>

#include "../rig/comedi_rig.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/workflow/deploy.hpp"

namespace pneuforce::workflow {
namespace {

using rig::testing::code_of;

// pneuforce deploy --rig comedi through the library, against a run database.
class ComediDeploy : public rig::testing::StandInCard {
 protected:
  void SetUp() override {
    rig::testing::StandInCard::SetUp();
    store_ = db::Store::open(dir_.path("runs.db"));
    std::ofstream(dir_.path("ref.csv")) << "t,f_ref\n0,100\n0.1,110\n0.2,100\n";
  }
  DeployRequest options() {
    DeployRequest o;
    o.controller = "pi";
    o.rig.rig = rig::RigBackendKind::comedi;
    o.rig.rig_config = rig_file();
    o.reference_csv = dir_.path("ref.csv");
    return o;
  }
  std::unique_ptr<db::Store> store_;
};

TEST_F(ComediDeploy, DryRunRecordsTheCalibratedSensorsWithTheValvesHeldSafe) {
  DeployRequest o = options();
  o.rig.dry_run = true;
  o.rig.pace = rig::Pace::fast;
  const auto out = deploy(o, *store_, nullptr);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_EQ(out[0].status, db::RunStatus::finished) << out[0].failure;
  EXPECT_EQ(out[0].backend, "comedi");
  const db::RigLog log = store_->samples(out[0].run_id);
  ASSERT_EQ(log.rows(), 300u);  // 0.2 s and two 0.05 s ramps
  for (std::size_t i = 0; i < log.rows(); ++i) {
    ASSERT_NEAR(log.column("f")[i], 100.0, 0.1) << i;
    ASSERT_NEAR(log.column("p1")[i], 3.01325e5, 100.0) << i;
    ASSERT_NEAR(log.column("x")[i], 0.045, 1e-5) << i;
    ASSERT_EQ(log.column("u1")[i], -0.2) << i;
    ASSERT_EQ(log.column("u2")[i], 0.1) << i;
  }
  // Nothing but the safe values ever reached the card.
  EXPECT_EQ(fake_comedi_output_min_code(1, 0), code_of(4.0, 0.0, 10.0));
  EXPECT_EQ(fake_comedi_output_max_code(1, 0), code_of(4.0, 0.0, 10.0));
  EXPECT_EQ(fake_comedi_output_min_code(1, 1), code_of(4.5, -10.0, 10.0));
  EXPECT_EQ(fake_comedi_output_max_code(1, 1), code_of(4.5, -10.0, 10.0));
  EXPECT_EQ(fake_comedi_open_handles(), 0);
  EXPECT_TRUE(store_->artifact(out[0].run_id, "rig.toml"));
}

TEST_F(ComediDeploy, AMisconfiguredCardIsRefusedBeforeAnyRunExists) {
  DeployRequest o = options();
  o.rig.rig_config = rig_file(rig::testing::edited(rig::testing::comedi_rig_toml(device_), "[comedi.p1]\nchannel = 1",
                                                   "[comedi.p1]\nchannel = 99"));
  try {
    deploy(o, *store_, nullptr);
    FAIL() << "expected a refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("comedi.p1.channel = 99"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(store_->list_runs({}).empty());
  EXPECT_EQ(fake_comedi_write_calls(), 0);
}

// What the loop's thread is while it runs, seen from inside comedi_do_insnlist.
struct Inside {
  int policy = -1, priority = -1;
  long locked_kb = -1;
};

long vm_locked_kb() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return -1;
  char line[256];
  long kb = -1;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "VmLck: %ld kB", &kb) == 1) break;
  std::fclose(f);
  return kb;
}

void look_inside(long call, void* user) {
  if (call != 100) return;  // once, mid-run: one period pays for reading /proc
  auto* in = static_cast<Inside*>(user);
  in->policy = sched_getscheduler(0);
  sched_param p{};
  sched_getparam(0, &p);
  in->priority = p.sched_priority;
  in->locked_kb = vm_locked_kb();
}

bool may_use_fifo() {
  sched_param p{};
  p.sched_priority = 1;
  if (sched_setscheduler(0, SCHED_FIFO, &p) != 0) return false;
  p.sched_priority = 0;
  sched_setscheduler(0, SCHED_OTHER, &p);
  return true;
}

// A short real-time deployment (0.3 s of 1 ms periods that sleep between them: a SCHED_FIFO
// thread that cannot starve the machine's cores).
TEST_F(ComediDeploy, RealtimeDeploymentRunsUnderSchedFifoAtTheRigsPriorityWithMemoryLocked) {
  Inside inside;
  fake_comedi_set_read_hook(look_inside, &inside);
  DeployRequest o = options();
  // A loaded CI machine may stall the VM for 100 ms: that is not what this test is about.
  o.rig.rig_config = rig_file(rig::testing::comedi_rig_toml(device_) + "[limits]\nmax_consecutive_overruns = 0\n");
  o.rig.pace = rig::Pace::realtime;
  o.rig.realtime_scheduling = true;
  const bool privileged = may_use_fifo();
  RecordProperty("privileged", privileged ? "yes" : "no");
  std::FILE* progress = std::tmpfile();
  const auto out = deploy(o, *store_, progress);
  ASSERT_EQ(out.size(), 1u);
  const rig::DeploySummary& d = out[0];
  EXPECT_EQ(d.loop.timing.periods + d.loop.timing.missed_periods, 300);
  ASSERT_NE(inside.policy, -1) << "the hook never ran";
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);  // undone after the run
  if (privileged) {
    EXPECT_EQ(d.status, db::RunStatus::finished) << d.failure;
    EXPECT_TRUE(d.fifo);
    EXPECT_EQ(inside.policy, SCHED_FIFO);
    EXPECT_EQ(inside.priority, 67);  // rt_priority of the rig file
    EXPECT_TRUE(d.memory_locked);
#if defined(__SANITIZE_ADDRESS__)
    // ASan turns mlockall into a no-op (it would lock the shadow memory): the call succeeded,
    // the kernel has nothing locked.
    EXPECT_GE(inside.locked_kb, 0);
#else
    EXPECT_GT(inside.locked_kb, 1024) << "VmLck inside the loop";
#endif
    EXPECT_TRUE(d.warnings.empty());
  } else {
    EXPECT_FALSE(d.fifo);
    EXPECT_EQ(inside.policy, SCHED_OTHER);
    ASSERT_FALSE(d.warnings.empty());
    for (const auto& w : d.warnings) EXPECT_EQ(w.find('\n'), std::string::npos) << w;
    std::rewind(progress);
    char line[512] = {};
    std::size_t printed = 0;
    while (std::fgets(line, sizeof line, progress)) printed += std::string(line).rfind("deploy: warning: ", 0) == 0;
    EXPECT_EQ(printed, d.warnings.size());
  }
  std::fclose(progress);
  EXPECT_EQ(vm_locked_kb(), 0);  // munlockall after the run
}

}  // namespace
}  // namespace pneuforce::workflow
