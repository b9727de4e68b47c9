#pragma once
// The hardware side of the rig driver, after ros2_control's hardware interface: a lifecycle
// (configure, activate, read/write once per period, deactivate) and nothing about the
// controller. read() and write() run inside the real-time loop: they allocate nothing, throw
// nothing and answer ok, error (the loop goes safe and aborts) or deactivate (the backend asks
// for a normal stop). configure() and activate() run before the loop and throw InputError with
// one clear line when the rig cannot be used.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace pneuforce::rig {

struct RigConfig;

enum class IoStatus { ok, error, deactivate };

// One bit per sensor, for the converter saturation flags of a sample.
enum SensorBit : unsigned {
  kForceBit = 1u << 0,
  kP1Bit = 1u << 1,
  kP2Bit = 1u << 2,
  kPositionBit = 1u << 3,
  kSupplyBit = 1u << 4,
};

// What the sensors read at the start of one control period, in SI units.
struct RigSample {
  double t = 0.0;                    // s since activation
  double f = 0.0;                    // contact force, N
  double p1 = 0.0, p2 = 0.0;         // chamber pressures, Pa abs
  double x = 0.0;                    // piston position, m
  double ps = std::nan("");          // supply pressure, Pa abs (NaN when not measured)
  double f_true = std::nan("");      // true contact force (simulated rigs only, for metrics)
  unsigned saturated = 0;            // SensorBit set when that converter sat at a rail
};

// Normalized valve commands in [-1, 1], as rig-log.md's u1, u2.
struct RigCommand {
  double u1 = 0.0, u2 = 0.0;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual const char* name() const noexcept = 0;

  // Opens the hardware, checks the configuration against it and sets the outputs safe.
  virtual void configure() = 0;
  // Called once, right before the first period; the outputs are still safe.
  virtual void activate() = 0;
  // t_s is the period's time since activation (k * period): the sensors are read at it.
  virtual IoStatus read(double t_s, RigSample* sample) noexcept = 0;
  // Applies the commands for the period that started at t_s.
  virtual IoStatus write(double t_s, const RigCommand& command) noexcept = 0;
  // Sets the outputs to their safe values and releases the hardware; safe to call twice.
  // false: the safe values could not be written (last_error() says why); the loop reports it.
  virtual bool deactivate() noexcept = 0;

  virtual bool measures_supply() const noexcept { return false; }
  // Supply air used since activation, kg (NaN when the rig cannot know).
  virtual double air_used_kg() const noexcept { return std::nan(""); }
  // Why the last read or write answered error (a static or member buffer: no allocation).
  virtual const char* last_error() const noexcept { return ""; }
};

// Backends chosen by name from a rig configuration (OSQP-style): "sim" and "comedi". The
// scripted backend replays arrays and is built directly by tests.
std::vector<std::string> backend_names();
// payload_kg < 0: the configuration's (sim: 0). Throws InputError for an unknown name.
std::unique_ptr<Backend> make_backend(const std::string& name, const RigConfig& config,
                                      double payload_kg, double initial_force_n);

}  // namespace pneuforce::rig
