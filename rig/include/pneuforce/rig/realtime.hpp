#pragma once
// What a real-time run needs from the process: memory locked (no page faults in the loop) and
// SCHED_FIFO for the loop's thread. Each is applied when the process may and reported as a
// warning when it may not (an unprivileged user on a stock kernel still gets a working, if
// less punctual, loop). SIGINT/SIGTERM are db/stop_signal.hpp's: a flag the loop polls.
#include <string>
#include <vector>

namespace pneuforce::rig {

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
