// RealtimeScope where the process may not have real-time rights: each refusal is one clear
// line, and the loop runs on without them. (Where it may, test_comedi_loop.cpp checks SCHED_FIFO
// and locked memory from inside a deployment's loop.)
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

#include "pneuforce/rig/realtime.hpp"

namespace pneuforce::rig {
namespace {

// In the child: drop the rights (root: become nobody, which drops CAP_SYS_NICE and
// CAP_IPC_LOCK; anyone: RLIMIT_RTPRIO 0 and a 64 KiB memlock limit), then ask for both.
[[noreturn]] void ask_without_rights() {
  const rlimit no_rtprio{0, 0}, small_memlock{64 << 10, 64 << 10};
  if (setrlimit(RLIMIT_RTPRIO, &no_rtprio) != 0 || setrlimit(RLIMIT_MEMLOCK, &small_memlock) != 0) std::_Exit(3);
  if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) std::_Exit(4);
  int status = 0;
  {
    RealtimeScope rt(80, true);
    if (rt.fifo() || rt.memory_locked()) status = 5;
    if (rt.warnings().size() != 2) status = 6;
    for (const auto& w : rt.warnings()) {
      if (w.find('\n') != std::string::npos) status = 7;
      std::fprintf(stderr, "warning: %s\n", w.c_str());
    }
    if (sched_getscheduler(0) != SCHED_OTHER) status = 8;
  }
  std::fflush(stderr);
  std::_Exit(status);
}

TEST(RealtimeScopeDeathTest, WithoutTheRightsEachRefusalIsOneLineNamingTheFix) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(ask_without_rights(), ::testing::ExitedWithCode(0),
              "warning: memory not locked \\(memlock limit 64 KiB is too small to lock the process\\): page faults may "
              "delay the loop; set 'memlock unlimited' in /etc/security/limits.conf \\(docs/rig.md\\)\n"
              "warning: SCHED_FIFO priority 80 refused \\(Operation not permitted\\): the loop runs at normal priority; "
              "grant 'rtprio' in limits.conf or CAP_SYS_NICE \\(docs/rig.md\\)\n");
}

TEST(RealtimeScope, SwitchedOffItAsksForNothing) {
  RealtimeScope rt(80, false);
  EXPECT_FALSE(rt.fifo());
  EXPECT_FALSE(rt.memory_locked());
  EXPECT_TRUE(rt.warnings().empty());
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);
}

}  // namespace
}  // namespace pneuforce::rig
