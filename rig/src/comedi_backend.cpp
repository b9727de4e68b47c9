#include "pneuforce/rig/comedi_backend.hpp"

#include <comedilib.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "pneuforce/core/error.hpp"

namespace pneuforce::rig {

double valve_volts(const ValveChannel& v, double u) {
  u = std::clamp(u, -1.0, 1.0);
  return v.volts_at_minus1 + 0.5 * (u + 1.0) * (v.volts_at_plus1 - v.volts_at_minus1);
}

double sensor_value(const SensorChannel& s, double volts) { return s.unit_per_volt * volts + s.offset; }

namespace {
constexpr int kInputs = 5;   // f, p1, p2, x, ps
constexpr int kOutputs = 2;

struct Converter {
  unsigned subdevice = 0, chanspec = 0;
  lsampl_t maxdata = 0;
  comedi_range range{};
};

const char* type_name(int type) {
  switch (type) {
    case COMEDI_SUBD_AI: return "an analog input";
    case COMEDI_SUBD_AO: return "an analog output";
    case COMEDI_SUBD_DI: return "a digital input";
    case COMEDI_SUBD_DO: return "a digital output";
    case COMEDI_SUBD_DIO: return "a digital I/O";
    case COMEDI_SUBD_COUNTER: return "a counter";
    case COMEDI_SUBD_TIMER: return "a timer";
    default: return "not an analog";
  }
}

class ComediBackend final : public Backend {
 public:
  ComediBackend(const ComediConfig& config, const RigCommand& safe) : config_(config), safe_(safe) {}
  ~ComediBackend() override { close_device(); }
  const char* name() const noexcept override { return "comedi"; }
  void configure() override;
  void activate() override;
  IoStatus read(double t_s, RigSample* sample) noexcept override;
  IoStatus write(double t_s, const RigCommand& command) noexcept override;
  bool deactivate() noexcept override;
  bool measures_supply() const noexcept override { return config_.ps.present; }
  const char* last_error() const noexcept override { return error_; }

 private:
  Converter open_converter(const char* name, int type, int subdevice, int channel, int range, int aref);
  void check_output_volts(const char* name, const ValveChannel& v, const Converter& c);
  bool write_raw(const RigCommand& command) noexcept;
  void close_device() noexcept;

  ComediConfig config_;
  RigCommand safe_;
  comedi_t* device_ = nullptr;
  const SensorChannel* sensors_[kInputs] = {};
  int inputs_ = 0;
  Converter in_[kInputs], out_[kOutputs];
  lsampl_t in_data_[kInputs] = {}, out_data_[kOutputs] = {};
  comedi_insn read_insns_[kInputs] = {}, write_insns_[kOutputs] = {};
  comedi_insnlist read_list_{}, write_list_{};
  const char* error_ = "";
};

// Every refusal names the rig file and its key (comedi.<name>.subdevice/channel/range), what the
// file says and what the card has.
Converter ComediBackend::open_converter(const char* name, int type, int subdevice, int channel, int range, int aref) {
  const std::string key = config_.source + ": comedi." + name + ".";
  const std::string card = config_.device + " subdevice " + std::to_string(subdevice);
  const auto sub = static_cast<unsigned>(subdevice), chan = static_cast<unsigned>(channel);
  const int actual = comedi_get_subdevice_type(device_, sub);
  if (actual < 0)
    throw InputError(key + "subdevice = " + std::to_string(subdevice) + ": " + config_.device + " has no such subdevice (" +
                     comedi_strerror(comedi_errno()) + "; comedi_board_info lists them)");
  if (actual != type)
    throw InputError(key + "subdevice = " + std::to_string(subdevice) + ": " + card + " is " + type_name(actual) +
                     " subdevice, expected " + type_name(type));
  const int channels = comedi_get_n_channels(device_, sub);
  if (channel >= channels)
    throw InputError(key + "channel = " + std::to_string(channel) + ": " + card + " has " + std::to_string(channels) +
                     " channels (0 to " + std::to_string(channels - 1) + ")");
  const int ranges = comedi_get_n_ranges(device_, sub, chan);
  if (range >= ranges)
    throw InputError(key + "range = " + std::to_string(range) + ": channel " + std::to_string(channel) + " of " + card +
                     " has " + std::to_string(ranges) + " ranges (0 to " + std::to_string(ranges - 1) + ")");
  Converter c;
  c.subdevice = sub;
  c.chanspec = CR_PACK(channel, range, aref);
  c.maxdata = comedi_get_maxdata(device_, sub, chan);
  const comedi_range* r = comedi_get_range(device_, sub, chan, static_cast<unsigned>(range));
  if (!r || c.maxdata == 0)
    throw InputError(key + "range: cannot read the converter's range from " + card + ": " + comedi_strerror(comedi_errno()));
  c.range = *r;
  return c;
}

// The map is linear, so -1 and +1 inside the range put every command (the safe one too) inside.
void ComediBackend::check_output_volts(const char* name, const ValveChannel& v, const Converter& c) {
  for (double u : {-1.0, 1.0}) {
    const double volts = valve_volts(v, u);
    if (volts < c.range.min - 1e-9 || volts > c.range.max + 1e-9)
      throw InputError(config_.source + ": comedi." + name + ": " + std::to_string(volts) + " V (u = " + std::to_string(u) +
                       ", from volts_at_minus1/volts_at_plus1) is outside the output range [" + std::to_string(c.range.min) + ", " +
                       std::to_string(c.range.max) + "] V of " + config_.device + " subdevice " +
                       std::to_string(c.subdevice) + " channel " + std::to_string(v.channel));
  }
}

void ComediBackend::configure() {
  if (::access(config_.device.c_str(), F_OK) != 0)
    throw InputError("comedi backend: device " + config_.device + " not found (" + config_.source + ", comedi.device)" +
                     ": no data acquisition card, or its Comedi driver is not loaded (docs/rig.md, 'Wiring a real rig')");
  device_ = comedi_open(config_.device.c_str());
  if (!device_) throw InputError("comedi backend: cannot open " + config_.device + " (" + config_.source + ", comedi.device): " +
                                  comedi_strerror(comedi_errno()));
  comedi_set_global_oor_behavior(COMEDI_OOR_NUMBER);  // rails are flagged from the raw codes
  const SensorChannel* all[kInputs] = {&config_.f, &config_.p1, &config_.p2, &config_.x, &config_.ps};
  const char* names[kInputs] = {"f", "p1", "p2", "x", "ps"};
  inputs_ = config_.ps.present ? kInputs : kInputs - 1;
  for (int i = 0; i < inputs_; ++i) {
    const SensorChannel& s = *all[i];
    sensors_[i] = all[i];
    in_[i] = open_converter(names[i], COMEDI_SUBD_AI, s.subdevice, s.channel, s.range, s.aref);
    read_insns_[i] = comedi_insn{INSN_READ, 1, &in_data_[i], in_[i].subdevice, in_[i].chanspec, {0, 0, 0}};
  }
  const ValveChannel* valves[kOutputs] = {&config_.u1, &config_.u2};
  for (int i = 0; i < kOutputs; ++i) {
    const ValveChannel& v = *valves[i];
    out_[i] = open_converter(i == 0 ? "u1" : "u2", COMEDI_SUBD_AO, v.subdevice, v.channel, v.range, v.aref);
    check_output_volts(i == 0 ? "u1" : "u2", v, out_[i]);
    write_insns_[i] = comedi_insn{INSN_WRITE, 1, &out_data_[i], out_[i].subdevice, out_[i].chanspec, {0, 0, 0}};
  }
  read_list_ = comedi_insnlist{static_cast<unsigned>(inputs_), read_insns_};
  write_list_ = comedi_insnlist{kOutputs, write_insns_};
  if (!write_raw(safe_)) throw InputError("comedi backend: " + config_.device + ": cannot set the valves safe: " + error_);
}

void ComediBackend::activate() {
  if (!write_raw(safe_))
    throw InputError("comedi backend: " + config_.device + ": cannot set the valves safe at activation: " + error_);
}

IoStatus ComediBackend::read(double t_s, RigSample* s) noexcept {
  // One ioctl for every input: the channels are sampled as close together as the card allows.
  if (comedi_do_insnlist(device_, &read_list_) != inputs_) {
    error_ = comedi_strerror(comedi_errno());
    return IoStatus::error;
  }
  double values[kInputs] = {0.0, 0.0, 0.0, 0.0, std::nan("")};
  const unsigned bits[kInputs] = {kForceBit, kP1Bit, kP2Bit, kPositionBit, kSupplyBit};
  s->saturated = 0;
  for (int i = 0; i < inputs_; ++i) {
    const lsampl_t raw = in_data_[i];
    // A force or pressure at a rail is a reading beyond the converter: the value is unknown.
    // The position sensor usually spans the stroke, so its rails are the cylinder's ends
    // (as on the simulated rig), a fault only where the rig file says so (x.rail_is_fault).
    if ((raw == 0 || raw >= in_[i].maxdata) && sensors_[i]->rail_is_fault) s->saturated |= bits[i];
    values[i] = sensor_value(*sensors_[i], comedi_to_phys(raw, &in_[i].range, in_[i].maxdata));
  }
  s->t = t_s;
  s->f = values[0];
  s->p1 = values[1];
  s->p2 = values[2];
  s->x = values[3];
  s->ps = values[4];
  s->f_true = std::nan("");
  return IoStatus::ok;
}

bool ComediBackend::write_raw(const RigCommand& command) noexcept {
  if (!device_) return false;
  out_data_[0] = comedi_from_phys(valve_volts(config_.u1, command.u1), &out_[0].range, out_[0].maxdata);
  out_data_[1] = comedi_from_phys(valve_volts(config_.u2, command.u2), &out_[1].range, out_[1].maxdata);
  if (comedi_do_insnlist(device_, &write_list_) != kOutputs) {
    error_ = comedi_strerror(comedi_errno());
    return false;
  }
  return true;
}

IoStatus ComediBackend::write(double t_s, const RigCommand& command) noexcept {
  (void)t_s;
  return write_raw(command) ? IoStatus::ok : IoStatus::error;
}

// A valve left where the last command put it is the one failure the rig must not hide: the
// caller (run_loop) reports it in the run's reason.
bool ComediBackend::deactivate() noexcept {
  if (!device_) return true;
  const bool safe = write_raw(safe_);
  close_device();
  return safe;
}

void ComediBackend::close_device() noexcept {
  if (device_) comedi_close(device_);
  device_ = nullptr;
}
}  // namespace

std::unique_ptr<Backend> make_comedi_backend(const ComediConfig& config, const RigCommand& safe) {
  return std::make_unique<ComediBackend>(config, safe);
}

}  // namespace pneuforce::rig
