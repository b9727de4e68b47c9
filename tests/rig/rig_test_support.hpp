#pragma once
// Test doubles for the rig driver: a sample sink with fixed capacity (the loop must be able to
// push into it without allocating) and a backend decorator that logs every command written.
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "pneuforce/controller/pi.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/rig/backend.hpp"
#include "pneuforce/rig/loop.hpp"
#include "pneuforce/rig/scripted_backend.hpp"
#include "pneuforce/rig/sim_backend.hpp"
#include "pneuforce/sim/scenario.hpp"

namespace pneuforce::rig::testing {

class RecordingWriter final : public db::SampleWriter {
 public:
  RecordingWriter(std::vector<std::string> columns, std::size_t capacity_rows)
      : columns_(std::move(columns)), capacity_(capacity_rows) {
    data_.reserve(capacity_ * columns_.size());
  }
  bool push(const double* values) noexcept override {
    if (rows_ >= capacity_) {
      ++dropped_;
      return false;
    }
    for (std::size_t c = 0; c < columns_.size(); ++c) data_.push_back(values[c]);
    ++rows_;
    return true;
  }
  void flush() override {}
  std::uint64_t rows_committed() const override { return rows_; }
  std::uint64_t rows_dropped() const override { return dropped_; }

  std::size_t rows() const { return rows_; }
  double at(std::size_t row, const std::string& column) const {
    for (std::size_t c = 0; c < columns_.size(); ++c)
      if (columns_[c] == column) return data_[row * columns_.size() + c];
    throw std::out_of_range("no column " + column);
  }

 private:
  std::vector<std::string> columns_;
  std::size_t capacity_;
  std::vector<double> data_;
  std::size_t rows_ = 0;
  std::uint64_t dropped_ = 0;
};

// Logs what the loop told the valves, period by period (capacity fixed up front).
class WriteLog final : public Backend {
 public:
  explicit WriteLog(Backend& inner, std::size_t capacity = 1 << 16) : inner_(inner) { writes_.reserve(capacity); }
  const char* name() const noexcept override { return inner_.name(); }
  void configure() override { inner_.configure(); }
  void activate() override { inner_.activate(); }
  IoStatus read(double t, RigSample* s) noexcept override { return inner_.read(t, s); }
  IoStatus write(double t, const RigCommand& c) noexcept override {
    if (writes_.size() < writes_.capacity()) writes_.push_back({t, c});
    return inner_.write(t, c);
  }
  bool deactivate() noexcept override { return inner_.deactivate(); }
  bool measures_supply() const noexcept override { return inner_.measures_supply(); }
  double air_used_kg() const noexcept override { return inner_.air_used_kg(); }
  const char* last_error() const noexcept override { return inner_.last_error(); }
  const std::vector<WrittenCommand>& writes() const { return writes_; }

 private:
  Backend& inner_;
  std::vector<WrittenCommand> writes_;
};

inline sim::Scenario short_scenario(const std::string& name, double duration_s) {
  sim::Scenario s = *sim::find_scenario(name);
  s.duration_s = duration_s;
  return s;
}

inline LoopOptions fast_options(double ramp_s = 0.1) {
  LoopOptions o;
  o.pace = Pace::fast;
  o.ramp_in_s = ramp_s;
  o.ramp_out_s = ramp_s;
  return o;
}

inline SimBackendOptions sim_options(double initial_force_n) {
  SimBackendOptions o;
  o.initial_force_n = initial_force_n;
  return o;
}

}  // namespace pneuforce::rig::testing
