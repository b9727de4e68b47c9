// The rig a deployment runs on.
#include "deploy_sources.hpp"

#include "pneuforce/core/error.hpp"
#include "pneuforce/rig/deploy.hpp"

namespace pneuforce::rig {

RigConfig rig_for(const DeployOptions& o) {
  RigConfig rig = o.rig_config.empty() ? default_sim_rig_config() : load_rig_config(o.rig_config);
  if (o.rig == RigBackendKind::comedi && !rig.comedi.f.present)
    throw InputError(rig.source + ": no [comedi] table: --rig comedi needs the card's channel map and calibration");
  rig.backend = to_string(o.rig);
  if (!o.sim_rig.empty() && o.rig == RigBackendKind::sim) {
    rig.sim.named_rig = o.sim_rig;
    if (o.rig_config.empty()) rig.name = "sim:" + o.sim_rig;
  }
  return rig;
}

}  // namespace pneuforce::rig
