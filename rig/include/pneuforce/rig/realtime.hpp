#pragma once
// What a real-time run needs from the process: memory locked (no page faults in the loop),
// SCHED_FIFO for the loop's thread, and SIGINT/SIGTERM turned into a flag the loop polls.
// Each is applied when the process may and reported as a warning when it may not (an
// unprivileged user on a stock kernel still gets a working, if less punctual, loop).
#include <atomic>
#include <string>
#include <vector>

namespace pneuforce::rig {

// The process-wide stop flag: 0, or the number of the signal that asked to stop.
std::atomic<int>& stop_flag();
// SIGINT and SIGTERM set stop_flag() and nothing else (no SA_RESTART: a sleeping loop wakes).
void install_stop_handlers();
void restore_stop_handlers();

// While it lives: mlockall(MCL_CURRENT | MCL_FUTURE) and SCHED_FIFO at `priority` for the
// calling thread; both undone on destruction.
class RealtimeScope {
 public:
  RealtimeScope(int priority, bool enable);
  ~RealtimeScope();
  RealtimeScope(const RealtimeScope&) = delete;
  RealtimeScope& operator=(const RealtimeScope&) = delete;

  bool memory_locked() const { return locked_; }
  bool fifo() const { return fifo_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  bool locked_ = false, fifo_ = false;
  int old_policy_ = 0;
  int old_priority_ = 0;
  std::vector<std::string> warnings_;
};

}  // namespace pneuforce::rig
