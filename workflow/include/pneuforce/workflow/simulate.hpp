#pragma once
// A simulation as a run: the simulated rig in open loop (commands from a CSV file) or closed
// loop (a controller on scenarios), recorded as a simulation run (opened before the first
// episode, so that an interrupted one is recorded as aborted) with the metrics of every
// scenario and, for one episode, its trace as samples.
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "pneuforce/sim/episode.hpp"
#include "pneuforce/workflow/termination.hpp"

namespace pneuforce::workflow {

struct SimulateRequest {
  std::string input_csv;                  // open loop: t,u1,u2
  std::string controller;                 // closed loop: pi, smc, smfc, FILE.toml or a run id
  std::vector<std::string> scenarios;     // sim::scenarios_by_name
  std::string reference_csv;              // closed loop: a reference t,f_ref
  std::string params_path;                // plant TOML over the simulated rig's
  double payload_kg = -1.0, f0_n = -1.0;  // < 0: the scenario's
  double kp = -1.0, ki = -1.0;            // >= 0: PI gains (with controller "pi")
  bool ideal = false;
  std::uint64_t seed = 1;
  std::string out_csv;  // write the one episode's rig log here
  std::string db_path;  // "" = no run
};

struct SimulateOutcome {
  std::string run_id;  // "" without a database
  bool closed_loop = false;
  std::string controller_kind;                                      // "" in open loop
  std::vector<std::pair<std::string, sim::EpisodeResult>> results;  // by scenario
  std::size_t rows_written = 0;                                     // to out_csv
  Termination termination = Termination::completed;                 // interrupted: the run is aborted, results partial
};

// The run's configuration as stored (what `runs compare` puts side by side).
std::string config_json(const SimulateRequest& request);

// Bad input is an InputError (the run, when created, ends failed with it). An episode that
// failed leaves the run failed with each scenario's failure; the caller decides the exit code.
SimulateOutcome run_simulation(const SimulateRequest& request, std::FILE* progress);

}  // namespace pneuforce::workflow
