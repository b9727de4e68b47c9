#pragma once
// A real rig through a Comedi data acquisition card (Debian libcomedi-dev): four analog inputs
// (force, both chamber pressures, position; supply pressure optional) and two analog outputs
// (the valves), with the channel map and the calibration of a rig TOML file. The converters'
// resolution and ranges are read from the card (comedi_get_maxdata, comedi_get_range), never
// assumed. Without a card, configure() refuses with a message that names the device; a channel
// map the card does not have is refused naming the rig file's key (comedi.f.channel, ...). A
// force or pressure converter at a rail flags the sample saturated; the position only with
// [comedi.x] rail_is_fault = true. Tests run it against tests/support/fake_comedi.
#include <memory>

#include "pneuforce/rig/backend.hpp"
#include "pneuforce/rig/rig_config.hpp"

namespace pneuforce::rig {

std::unique_ptr<Backend> make_comedi_backend(const ComediConfig& config, const RigCommand& safe);

// The calibration maps, exposed so that they can be checked without a card.
double valve_volts(const ValveChannel& valve, double u);              // u in [-1, 1] -> volts
double sensor_value(const SensorChannel& sensor, double volts);        // volts -> SI unit

}  // namespace pneuforce::rig
