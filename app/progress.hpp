#pragma once
// Progress of long work on stderr: on a terminal one line redrawn in place with the stage, the
// count and the time left; otherwise plain lines at each stage's start and end; nothing with
// --quiet. Results never go here: they go to stdout.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace pneuforce::app {

class StageProgress {
 public:
  // `weights` are the expected relative durations of the stages (for the time left).
  StageProgress(std::vector<std::pair<std::string, double>> stages, bool quiet);
  ~StageProgress();
  StageProgress(const StageProgress&) = delete;
  StageProgress& operator=(const StageProgress&) = delete;

  void begin(std::size_t index, const std::string& detail);
  void end(const std::string& outcome);
  double elapsed_s() const;

 private:
  void redraw_loop();
  void draw(bool final_line);
  std::vector<std::pair<std::string, double>> stages_;
  bool quiet_, terminal_;
  std::chrono::steady_clock::time_point start_, stage_start_;
  std::size_t current_ = 0;
  std::string detail_;
  double done_weight_ = 0.0, total_weight_ = 0.0;
  std::mutex mutex_;
  std::atomic<bool> running_{true}, active_{false};
  std::thread ticker_;
};

}  // namespace pneuforce::app
