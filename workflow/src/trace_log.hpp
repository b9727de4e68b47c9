#pragma once
// A simulated episode as a rig log (docs/rig-log.md) with the true states and controller internals
// as extra columns.
#include "pneuforce/db/rig_log.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/sim/episode.hpp"

namespace pneuforce::workflow {

db::RigLog trace_to_rig_log(const sim::Trace& trace, const plant::Params& truth, double period_s,
                            const std::string& rig_name, bool with_internals, bool with_reference);

}  // namespace pneuforce::workflow
