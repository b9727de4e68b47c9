#include "pneuforce/rig/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace pneuforce::rig {

namespace {
// With MCL_FUTURE every later allocation counts against RLIMIT_MEMLOCK and fails once it is
// reached, so a small limit (the usual 8 MB) is worse than no lock at all: the database
// writer would run out of memory mid-run.
constexpr rlim_t kMinLockable = rlim_t{1} << 30;

bool may_lock_everything(std::string* why) {
  rlimit limit{};
  if (getrlimit(RLIMIT_MEMLOCK, &limit) != 0) return false;
  if (geteuid() == 0 || limit.rlim_cur == RLIM_INFINITY || limit.rlim_cur >= kMinLockable) return true;
  *why = "memlock limit " + std::to_string(limit.rlim_cur >> 10) + " KiB is too small to lock the process";
  return false;
}
}  // namespace

RealtimeScope::RealtimeScope(int priority, bool enable) {
  if (!enable) return;
  std::string why;
  if (!may_lock_everything(&why)) {
    warnings_.push_back(
        "memory not locked (" + why +
        "): page faults may delay the loop; set 'memlock unlimited' in /etc/security/limits.conf (docs/rig.md)");
  } else if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    locked_ = true;
  } else {
    warnings_.push_back(
        std::string("mlockall failed (") + std::strerror(errno) +
        "): page faults may delay the loop; raise 'memlock' in /etc/security/limits.conf (docs/rig.md)");
  }
  sched_param old{};
  pthread_getschedparam(pthread_self(), &old_policy_, &old);
  old_priority_ = old.sched_priority;
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (rc == 0) {
    fifo_ = true;
  } else {
    warnings_.push_back(
        std::string("SCHED_FIFO priority ") + std::to_string(priority) + " refused (" + std::strerror(rc) +
        "): the loop runs at normal priority; grant 'rtprio' in limits.conf or CAP_SYS_NICE (docs/rig.md)");
  }
}

RealtimeScope::~RealtimeScope() {
  if (fifo_) {
    sched_param old{};
    old.sched_priority = old_priority_;
    pthread_setschedparam(pthread_self(), old_policy_, &old);
  }
  if (locked_) munlockall();
}

}  // namespace pneuforce::rig
