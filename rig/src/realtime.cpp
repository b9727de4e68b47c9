#include "pneuforce/rig/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <csignal>
#include <cstring>

namespace pneuforce::rig {

namespace {
std::atomic<int> g_stop{0};
static_assert(std::atomic<int>::is_always_lock_free, "the stop flag is written from a signal handler");

extern "C" void on_stop_signal(int signal_number) { g_stop.store(signal_number, std::memory_order_relaxed); }

struct sigaction g_old_int {}, g_old_term {};
bool g_installed = false;
}  // namespace

std::atomic<int>& stop_flag() { return g_stop; }

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, &g_old_int);
  sigaction(SIGTERM, &action, &g_old_term);
  g_installed = true;
}

void restore_stop_handlers() {
  if (!g_installed) return;
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
  g_installed = false;
}

RealtimeScope::RealtimeScope(int priority, bool enable) {
  if (!enable) return;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    locked_ = true;
  } else {
    warnings_.push_back(std::string("mlockall failed (") + std::strerror(errno) +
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
    warnings_.push_back(std::string("SCHED_FIFO priority ") + std::to_string(priority) + " refused (" + std::strerror(rc) +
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
