#pragma once
// An identification as a run: the logs (files or experiment runs) read, the plant fitted, the
// result stored with its lineage, and the parameters written to a file when asked.
#include <cstdio>
#include <string>
#include <vector>

#include "pneuforce/db/store.hpp"
#include "pneuforce/identify/identify.hpp"

namespace pneuforce::workflow {

struct IdentifyRequest {
  std::vector<std::string> estimation, validation;  // experiment run ids or rig log files
  std::string config_path;                          // identification TOML ("" = defaults)
  std::string out_path;                             // write the parameters here ("" = no file)
  identify::IdentifyOptions options;                // read from config_path by load_identify_request
  std::string profile_path;  // log profile (docs/log-profiles.md) for the files; "" = pneuforce's format
};

struct IdentifyOutcome {
  std::string run_id;
  identify::IdentifyResult result;
};

// A file path is read strictly as a rig log; anything else must name an experiment run.
db::RigLog load_log(db::Store& store, const std::string& what, std::string* run_id);

// Runs the identification as a run of `store` (created before any log is read, so that a
// refused log is a failed run too). The run ends finished when the result is ok, failed
// otherwise; the caller decides what a failed result means for its exit code.
IdentifyOutcome run_identification(db::Store& store, const IdentifyRequest& request, std::FILE* progress);

}  // namespace pneuforce::workflow
