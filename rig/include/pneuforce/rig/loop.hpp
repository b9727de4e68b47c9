#pragma once
// The one owner of the rig in real time: every period it wakes on an absolute CLOCK_MONOTONIC
// deadline, reads the sensors, lets the supervisor check them, steps the controller on the
// reference (ramped in from the measured force, ramped down at the end), rate-limits and
// writes the commands and pushes the sample to the recorder. Any trip, exception or stop
// signal writes the safe commands in that same period and ends the run aborted. A missed
// period is counted and skipped, never caught up in a burst. Inside the loop nothing
// allocates, does I/O or takes a lock a non-real-time thread could hold.
#include <optional>
#include <string>
#include <vector>

#include "pneuforce/controller/controller.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/rig/backend.hpp"
#include "pneuforce/rig/supervisor.hpp"
#include "pneuforce/rig/timing.hpp"
#include "pneuforce/sim/metrics.hpp"
#include "pneuforce/sim/scenario.hpp"

namespace pneuforce::rig {

enum class Pace { realtime, fast };
const char* pace_name(Pace pace);
std::optional<Pace> pace_from_string(const std::string& text);

// Where in a run a period is (the recorded "phase" column).
enum class Phase { ramp_in = 0, scenario = 1, ramp_out = 2 };

struct LoopOptions {
  double period_s = 1.0e-3;
  Pace pace = Pace::realtime;
  double ramp_in_s = 0.5;   // reference blends from the measured force to the scenario's start
  double ramp_out_s = 0.5;  // and at the end from the scenario's last value back to it
  bool dry_run = false;     // read and record the sensors; the valves stay safe
  RigCommand safe{};
  bool IsValid(std::string* error) const;
};

// The recorded columns in push order: rig-log.md's t,u1,u2,p1,p2,x,f,f_ref (+ ps when
// measured), then phase and the controller internals.
std::vector<std::string> sample_columns(bool with_supply);

struct LoopResult {
  bool aborted = false;
  TripEvent trip;
  std::string reason;              // describe(trip), "" when the run ended normally
  LoopTiming timing;
  sim::Metrics metrics;            // over the scenario phase (sim: true force; rig: measured)
  long long scenario_periods = 0;
  long long samples_pushed = 0, samples_dropped = 0;
  RigCommand last_written{};
  double start_force_n = 0.0;      // measured at activation
  double end_t_s = 0.0;            // t of the last period executed
  bool valves_safe = true;         // false: deactivate() could not write the safe values
};

struct LoopIo {
  Backend& backend;                // configured; run_loop activates and deactivates it
  controller::Controller* controller = nullptr;  // may be null with dry_run
  Supervisor& supervisor;
  db::SampleWriter* sink = nullptr;    // null: nothing recorded
  // Polled every period: a non-zero signal number (SIGINT, SIGTERM) stops the run. Normally
  // db::stop_signal, whose handler only records the signal.
  int (*stop_signal)() noexcept = nullptr;
};

LoopResult run_loop(LoopIo io, const sim::Scenario& scenario, const LoopOptions& options);

}  // namespace pneuforce::rig
