#pragma once
// A backend for tests: replays sensor readings from arrays (row k at period k, the last row
// held beyond the end) and records every command written, so that a test can see what the
// valves were told in which period. Recording capacity is fixed at construction: the loop
// never makes it allocate.
#include <cstddef>
#include <vector>

#include "pneuforce/rig/backend.hpp"

namespace pneuforce::rig {

struct ScriptedInput {
  std::vector<double> f, p1, p2, x;   // one value per period (equal lengths)
  std::vector<double> ps;             // empty: supply not measured
  std::vector<unsigned> saturated;    // empty: never saturated
};

// A script that reads the same values in every period.
ScriptedInput constant_script(std::size_t periods, double f_n, double p1_pa, double p2_pa, double x_m);

struct WrittenCommand {
  double t_s;
  RigCommand command;
};

class ScriptedBackend final : public Backend {
 public:
  ScriptedBackend(ScriptedInput input, double period_s, std::size_t max_writes = 1 << 16);
  const char* name() const noexcept override { return "scripted"; }
  void configure() override;
  void activate() override;
  IoStatus read(double t_s, RigSample* sample) noexcept override;
  IoStatus write(double t_s, const RigCommand& command) noexcept override;
  bool deactivate() noexcept override;
  bool measures_supply() const noexcept override { return !input_.ps.empty(); }

  // Every command written since activate(), in order (up to max_writes).
  const std::vector<WrittenCommand>& writes() const { return writes_; }
  int deactivations() const { return deactivations_; }
  int reads() const { return reads_; }

 private:
  ScriptedInput input_;
  double period_s_;
  std::vector<WrittenCommand> writes_;
  std::size_t max_writes_;
  int reads_ = 0, deactivations_ = 0;
};

}  // namespace pneuforce::rig
