// The documented defaults of the SMC and the hand-set default SMFC are the structs' own member
// initializers (smfc.hpp); docs/controller.md, "Defaults", says where each number comes from:
// the force rate per unit command measured on the simulated rig (about 8e3 N/s of contact
// force with both valves) and the six reference cases.
#include "pneuforce/controller/smfc.hpp"

namespace pneuforce::controller {

SmcConfig default_smc_config() { return SmcConfig{}; }
SmfcConfig default_smfc_config() { return SmfcConfig{}; }

}  // namespace pneuforce::controller
