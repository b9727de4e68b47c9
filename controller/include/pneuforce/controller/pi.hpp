#pragma once
// The PI baseline of smfc.md: u1 = kp*dF + ki*IdF, u2 = -u1, on the shared filter, plus the
// equivalent control when enabled (u_i = u_eq,i + u_pi,i), clamped.
#include <string>

#include "pneuforce/controller/controller.hpp"
#include "pneuforce/controller/equivalent_control.hpp"
#include "pneuforce/controller/force_filter.hpp"

namespace pneuforce::controller {

struct PiConfig {
  double kp = 0.002;        // 1/N  (hand-set: stable on all six reference cases)
  double ki = 0.05;         // 1/(N s)
  double filter_hz = 50.0;
  double period_s = 1.0e-3;
  EquivalentControlConfig equivalent;  // u = u_eq + u_pi (off by default)
  bool IsValid(std::string* error) const;
  friend bool operator==(const PiConfig&, const PiConfig&) = default;
};

class PiController final : public Controller {
 public:
  explicit PiController(const PiConfig& config);
  void reset(const Measurement& initial, const Reference& reference) override;
  Command step(const Measurement& measurement, const Reference& reference) override;
  const Internals& internals() const override { return internals_; }
  std::string kind() const override { return "pi"; }
  double period_s() const override { return config_.period_s; }
  std::unique_ptr<Controller> clone() const override;
  const PiConfig& config() const { return config_; }

 private:
  PiConfig config_;
  ForceSignals signals_;
  EquivalentControl equivalent_;
  Internals internals_;
};

}  // namespace pneuforce::controller
