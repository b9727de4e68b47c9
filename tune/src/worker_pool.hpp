#pragma once
// A small fixed pool: threads - 1 workers created once, the calling thread joins in. run()
// hands out job indices 0..jobs-1 through an atomic counter; which thread runs which job does
// not matter to the caller as long as each job writes only its own slot (that is what makes
// the objective deterministic whatever the thread timing).
#include <atomic>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace pneuforce::tune {

class WorkerPool {
 public:
  // fn(worker, job): worker in [0, size()) names the thread's own scratch (its controller).
  using Job = std::function<void(int worker, int job)>;

  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }
  // Runs every job and returns when all are done; rethrows the first exception of a job.
  void run(int jobs, const Job& fn);

 private:
  void worker_loop(int worker);
  void drain(int worker);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const Job* job_ = nullptr;
  int jobs_ = 0;
  std::atomic<int> next_{0};
  int busy_ = 0;  // workers still inside the current batch
  unsigned long long generation_ = 0;
  bool stopping_ = false;
  std::exception_ptr error_;
};

}  // namespace pneuforce::tune
