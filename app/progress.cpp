#include "progress.hpp"

#include <unistd.h>

#include <cmath>

namespace pneuforce::app {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
std::string clock_text(double s) {
  char buf[32];
  const int total = static_cast<int>(std::lround(std::max(s, 0.0)));
  std::snprintf(buf, sizeof buf, "%d:%02d", total / 60, total % 60);
  return buf;
}
}  // namespace

StageProgress::StageProgress(std::vector<std::pair<std::string, double>> stages, bool quiet)
    : stages_(std::move(stages)),
      quiet_(quiet),
      terminal_(!quiet && isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      stage_start_(start_) {
  for (const auto& s : stages_) total_weight_ += s.second;
  if (terminal_) ticker_ = std::thread([this] { redraw_loop(); });
}

StageProgress::~StageProgress() {
  running_ = false;
  if (ticker_.joinable()) ticker_.join();
}

double StageProgress::elapsed_s() const { return seconds_since(start_); }

void StageProgress::begin(std::size_t index, const std::string& detail) {
  std::lock_guard lock(mutex_);
  current_ = index;
  detail_ = detail;
  stage_start_ = std::chrono::steady_clock::now();
  active_ = true;
  if (quiet_) return;
  if (terminal_) {
    draw(false);
  } else {
    std::fprintf(stderr, "demo: [%zu/%zu] %s: %s\n", index + 1, stages_.size(), stages_[index].first.c_str(),
                 detail.c_str());
  }
}

void StageProgress::end(const std::string& outcome) {
  std::lock_guard lock(mutex_);
  active_ = false;
  done_weight_ += stages_[current_].second;
  if (quiet_) return;
  if (terminal_) std::fprintf(stderr, "\r\033[K");
  std::fprintf(stderr, "demo: [%zu/%zu] %s: %s (%.1f s)\n", current_ + 1, stages_.size(),
               stages_[current_].first.c_str(), outcome.c_str(), seconds_since(stage_start_));
}

void StageProgress::draw(bool) {
  const double elapsed = elapsed_s();
  const double stage_elapsed = seconds_since(stage_start_);
  // Time left from the weights, scaled by how fast the finished stages went.
  const double rate = done_weight_ > 0.0 ? (elapsed - stage_elapsed) / done_weight_ : 1.0;
  const double left = std::max(0.0, (total_weight_ - done_weight_) * rate - stage_elapsed);
  std::fprintf(stderr, "\r\033[Kdemo: [%zu/%zu] %s: %s  %s elapsed, ~%s left", current_ + 1, stages_.size(),
               stages_[current_].first.c_str(), detail_.c_str(), clock_text(elapsed).c_str(), clock_text(left).c_str());
  std::fflush(stderr);
}

void StageProgress::redraw_loop() {
  while (running_) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    std::lock_guard lock(mutex_);
    if (active_) draw(false);
  }
}

}  // namespace pneuforce::app
