#pragma once
// The mechanics study's cross-checks (study.cpp): the slide's force balance
// M a + B v + Fc t(v) (1 - e(v)) = F - Fs e(v) t(v), t = tanh(v / smoothing),
// e = exp(-(v / vs)^2), solved for (M, B, Fc) as a linear regression on the parallel-filtered
// signals (the same Gaussian as the identification), the other parameters fixed at `truth`.
#include "internal.hpp"

namespace pneuforce::identify::detail {

struct IdimEstimate {
  double est[3] = {0, 0, 0};  // mass, viscous, Coulomb
  double se[3] = {0, 0, 0};
  int iterations = 0;  // IDIM-IV: simulations run
  bool ok = true;      // IDIM-IV: false when a simulation left the stroke or it did not converge
};

// IDIM-LS: ordinary least squares with the friction of the filtered velocity, and its textbook
// errors s^2 (X^T X)^-1, which assume white equation errors.
IdimEstimate idim_ls(const LogData& log, const plant::Params& truth);

// IDIM-IV (Gautier, Janot, Vandanjon 2013): the friction columns are the filtered friction of
// the central-difference velocity; the instruments are the same regressors computed from the
// model's mechanics simulated with the previous estimate, driven by the measured pressures.
// Iterated from `start` until no estimate moves by 1e-6 relative (at most 10 simulations);
// errors (Z^T X)^-1 S (X^T Z)^-1 with S the Bartlett (Newey-West) sum of the scores z_k e_k
// over 4 filter half-widths of lags, e = y - X theta: the filters colour e.
IdimEstimate idim_iv(const LogData& log, const plant::Params& truth, const IdimEstimate& start);

}  // namespace pneuforce::identify::detail
