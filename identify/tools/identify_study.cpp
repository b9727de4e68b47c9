// The Monte Carlo study of docs/identification.md ("Intervals that mean what they say"):
//   build/identify/identify_study mechanics [SEEDS] [DURATION_S]
//   build/identify/identify_study joint [SEEDS] [DURATION_S] [STOP_FRACTION] [grid] [norepair]
//                                 [keeprail] [restart] [norestart] [verbose] [first=N] [seeds=A,B,...] [csv=PATH]
// prints the coverage table in Markdown.
//   build/identify/identify_study mismatch [DURATION_S] [SEED]
// identifies the default three-stage fit on simulated-rig logs with each mismatch of
// plant::Mismatch (docs/identification.md, "Model mismatch") and prints the bias of every
// identified parameter, the validation fit % and the residual diagnostics' verdict.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "pneuforce/core/error.hpp"
#include "pneuforce/identify/experiment.hpp"
#include "pneuforce/identify/study.hpp"

namespace {
namespace id = pneuforce::identify;
namespace pl = pneuforce::plant;

pneuforce::db::RigLog make_log(const std::string& design, double duration_s, double payload_kg, std::uint64_t seed,
                               pl::Mismatch mismatch) {
  id::ExperimentOptions o;
  o.design = design;
  o.duration_s = duration_s;
  o.payload_kg = payload_kg;
  o.seed = seed;
  o.mismatch = mismatch;
  id::ExperimentResult r = id::run_experiment(o);
  if (!r.ok) throw pneuforce::InputError(design + " with " + pl::to_string(mismatch) + ": " + r.failure);
  r.log.set_meta("source", design + "-" + std::to_string(seed));
  return r.log;
}

// The logs of the CI accuracy case (multisine, random-steps with 3 kg, chirp; validation: a
// multisine with 1 kg), the truth the simulated rig's own parameters, the start the reference
// rig's (the same identified values): a bias is the mismatch's, not the start's.
int mismatch_study(double duration_s, std::uint64_t seed, const std::string& command) {
  const pl::Params truth = pl::simulated_rig_params();
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> cells;
  std::string verdicts, notes;
  // Per log: the judged channels' Ljung-Box Q (and the largest's channel) for each mismatch.
  std::vector<std::string> q_logs;
  std::vector<std::vector<std::string>> q_cells;
  for (const std::string& name : pl::mismatch_names()) {
    const pl::Mismatch m = *pl::parse_mismatch(name);
    const std::vector<pneuforce::db::RigLog> est = {make_log("multisine", duration_s, 0.0, seed, m),
                                                    make_log("random-steps", duration_s, 3.0, seed + 1, m),
                                                    make_log("chirp", duration_s, 0.0, seed + 2, m)};
    const std::vector<pneuforce::db::RigLog> val = {make_log("multisine", duration_s, 1.0, seed + 3, m)};
    id::IdentifyOptions o;
    o.max_iterations = 60;
    const auto t0 = std::chrono::steady_clock::now();
    const id::IdentifyResult r = id::identify(est, val, o);
    const double time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<std::string> column;
    std::vector<std::string> rows;
    for (const auto& e : r.estimates) {
      if (e.fixed) continue;
      rows.push_back(e.name);
      char buf[64];
      const double bias = 100.0 * (e.estimate / truth[e.id] - 1.0);
      const bool covered = truth[e.id] >= e.ci_low && truth[e.id] <= e.ci_high;
      std::snprintf(buf, sizeof buf, "%+.1f %%%s", bias, covered ? "" : " *");
      column.push_back(buf);
    }
    for (const auto& fit : r.summary.fits) {
      if (fit.role != "validation") continue;
      for (const auto& c : fit.channels) {
        rows.push_back("validation fit " + c.channel);
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.1f %%", c.fit_percent);
        column.push_back(buf);
      }
    }
    std::vector<std::string> q_column;
    std::vector<std::string> logs;
    for (const auto& d : r.summary.diagnostics) {
      if (d.quantization_limited) continue;
      auto at = std::find(logs.begin(), logs.end(), d.log);
      if (at == logs.end()) logs.push_back(d.log), q_column.emplace_back(), at = logs.end() - 1;
      std::string& cell = q_column[static_cast<std::size_t>(at - logs.begin())];
      char buf[48];
      std::snprintf(buf, sizeof buf, "%s%s %.0f%s", cell.empty() ? "" : ", ", d.channel.c_str(), d.ljung_box_q,
                    d.white && d.uncorrelated ? ""
                    : d.white                 ? " x"
                                              : " *");
      cell += buf;
    }
    if (q_logs.empty()) q_logs = logs;
    q_cells.push_back(q_column);
    if (header.empty()) header = rows;
    cells.push_back(column);
    char line[96];
    std::snprintf(line, sizeof line, "%s (%.0f s, %s)", name.c_str(), time_s, r.summary.ok ? "ok" : "FAILED");
    verdicts += std::string("- **") + line + "**: " +
                (r.summary.ok ? (r.summary.explains.empty() ? "every residual explained" : r.summary.explains)
                              : r.summary.message) +
                "\n";
    std::fprintf(stderr, "%s\n", line);
  }
  std::printf("Command: `%s`\n\n| parameter |", command.c_str());
  for (const std::string& name : pl::mismatch_names()) std::printf(" %s |", name.c_str());
  std::printf("\n|---|");
  for (std::size_t i = 0; i < pl::mismatch_names().size(); ++i) std::printf("---:|");
  std::printf("\n");
  for (std::size_t r = 0; r < header.size(); ++r) {
    std::printf("| %s |", header[r].c_str());
    for (const auto& column : cells) std::printf(" %s |", r < column.size() ? column[r].c_str() : "");
    std::printf("\n");
  }
  std::printf("\nBias = estimate / truth - 1; * = the 95 %% interval misses the truth.\n\n");
  std::printf(
      "Ljung-Box Q of the judged channels' free-run residuals (25 lags of 20 ms; limit 44.3; * coloured, x "
      "white but input-correlated)\n\n| log |");
  for (const std::string& name : pl::mismatch_names()) std::printf(" %s |", name.c_str());
  std::printf("\n|---|");
  for (std::size_t i = 0; i < pl::mismatch_names().size(); ++i) std::printf("---|");
  std::printf("\n");
  for (std::size_t r = 0; r < q_logs.size(); ++r) {
    std::printf("| %s |", q_logs[r].c_str());
    for (const auto& column : q_cells) std::printf(" %s |", r < column.size() ? column[r].c_str() : "");
    std::printf("\n");
  }
  std::printf("\n%s", verdicts.c_str());
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "mismatch") {
    std::string command = "build/identify/identify_study";
    for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
    try {
      return mismatch_study(argc > 2 ? std::atof(argv[2]) : 5.0,
                            argc > 3 ? static_cast<std::uint64_t>(std::atoll(argv[3])) : 31, command);
    } catch (const pneuforce::InputError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
  }
  if (argc < 2 || (std::string(argv[1]) != "mechanics" && std::string(argv[1]) != "joint")) {
    std::fprintf(stderr,
                 "usage: identify_study mechanics|joint [SEEDS] [DURATION_S] [STOP_FRACTION] [grid] [norepair] "
                 "[keeprail] [restart] [norestart] [verbose] [first=N] [seeds=A,B,...] [csv=PATH] | mismatch "
                 "[DURATION_S] [SEED]\n");
    return 1;
  }
  id::StudyOptions o;
  o.study = std::string(argv[1]) == "joint" ? id::StudyCase::joint : id::StudyCase::mechanics;
  if (argc > 2) o.seeds = std::atoi(argv[2]);
  if (argc > 3) o.duration_s = std::atof(argv[3]);
  if (argc > 4) o.stop_fraction_of_std_error = std::atof(argv[4]);
  // Words after the stop fraction: grid, norepair, keeprail (ablations), first=N, csv=PATH.
  for (int i = 5; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "grid")
      o.friction_grid = true;
    else if (word == "norepair")
      o.segment_repair = false;
    else if (word == "keeprail")
      o.drop_force_at_rail = false;
    else if (word == "restart")
      o.friction_restart = true;
    else if (word == "norestart")
      o.friction_restart = false;
    else if (word == "verbose")
      o.verbose = true;
    else if (word.rfind("first=", 0) == 0)
      o.first_seed = static_cast<std::uint64_t>(std::atoll(word.c_str() + 6));
    else if (word.rfind("csv=", 0) == 0)
      o.per_seed_csv = word.substr(4);
    else if (word.rfind("seeds=", 0) == 0) {  // seeds=2,6,9: those seeds only
      std::string list = word.substr(6);
      for (std::size_t at = 0; at < list.size();) {
        const std::size_t comma = std::min(list.find(',', at), list.size());
        o.seed_list.push_back(static_cast<std::uint64_t>(std::atoll(list.substr(at, comma - at).c_str())));
        at = comma + 1;
      }
      o.seeds = static_cast<int>(o.seed_list.size());
    } else if (word != "nogrid") {
      std::fprintf(stderr,
                   "identify_study: unknown word '%s' (grid, norepair, keeprail, restart, norestart, verbose, first=N, "
                   "seeds=A,B,..., csv=PATH)\n",
                   word.c_str());
      return 1;
    }
  }
  std::string command = "build/identify/identify_study";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  try {
    const id::StudyResult r = id::run_study(o);
    std::printf("%s", r.markdown(command).c_str());
    return r.failed == 0 ? 0 : 2;
  } catch (const pneuforce::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
