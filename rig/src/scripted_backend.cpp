#include "pneuforce/rig/scripted_backend.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "pneuforce/core/error.hpp"

namespace pneuforce::rig {

ScriptedInput constant_script(std::size_t periods, double f_n, double p1_pa, double p2_pa, double x_m) {
  ScriptedInput in;
  in.f.assign(periods, f_n);
  in.p1.assign(periods, p1_pa);
  in.p2.assign(periods, p2_pa);
  in.x.assign(periods, x_m);
  return in;
}

ScriptedBackend::ScriptedBackend(ScriptedInput input, double period_s, std::size_t max_writes)
    : input_(std::move(input)), period_s_(period_s), max_writes_(max_writes) {
  writes_.reserve(max_writes_);
}

void ScriptedBackend::configure() {
  const std::size_t n = input_.f.size();
  if (n == 0) throw InputError("scripted backend: the script has no rows");
  if (input_.p1.size() != n || input_.p2.size() != n || input_.x.size() != n ||
      (!input_.ps.empty() && input_.ps.size() != n) || (!input_.saturated.empty() && input_.saturated.size() != n))
    throw InputError("scripted backend: f, p1, p2, x (and ps, saturated when given) need equal lengths");
}

void ScriptedBackend::activate() {
  writes_.clear();
  reads_ = 0;
}

IoStatus ScriptedBackend::read(double t_s, RigSample* s) noexcept {
  ++reads_;
  const auto k = static_cast<std::size_t>(std::max(0.0, std::round(t_s / period_s_)));
  const std::size_t row = std::min(k, input_.f.size() - 1);
  s->t = t_s;
  s->f = input_.f[row];
  s->p1 = input_.p1[row];
  s->p2 = input_.p2[row];
  s->x = input_.x[row];
  s->ps = input_.ps.empty() ? std::nan("") : input_.ps[row];
  s->f_true = std::nan("");
  s->saturated = input_.saturated.empty() ? 0u : input_.saturated[row];
  return IoStatus::ok;
}

IoStatus ScriptedBackend::write(double t_s, const RigCommand& command) noexcept {
  if (writes_.size() < max_writes_) writes_.push_back({t_s, command});
  return IoStatus::ok;
}

bool ScriptedBackend::deactivate() noexcept {
  ++deactivations_;
  return true;
}

}  // namespace pneuforce::rig
