// The documented defaults of the SMC and the paper-default SMFC (docs/controller.md,
// "Defaults"): where each number comes from is written there, from the plant's force rate per
// unit command (b ~ 1.5e4 N/s per valve) and from the six reference cases on the simulated rig.
#include "pneuforce/controller/smfc.hpp"

namespace pneuforce::controller {

SmcConfig default_smc_config() { return SmcConfig{}; }

namespace {
FuzzySystemConfig uniform(double input_scale, double gain_min, double gain_max) {
  FuzzySystemConfig f;
  f.input_scale = input_scale;
  f.in_b1 = f.out_b1 = 1.0 / 3.0;
  f.in_b2 = f.out_b2 = 2.0 / 3.0;
  f.gain_min = gain_min;
  f.gain_max = gain_max;
  return f;
}
}  // namespace

SmfcConfig default_smfc_config() {
  SmfcConfig c;
  c.c1 = uniform(5.0, 10.0, 40.0);
  c.valve[0].alpha1 = uniform(5.0, 0.01, 0.08);
  c.valve[0].alpha2 = uniform(30.0, 0.001, 0.004);
  c.valve[0].lambda = uniform(50.0, 0.0, 0.1);
  c.valve[1] = c.valve[0];
  c.share_valve_tuners = true;
  c.eps = 20.0;
  return c;
}

}  // namespace pneuforce::controller
