#pragma once
// A family of emulated plants around one calibrated emulator: the rigs a controller may meet that
// differ from the one it was tuned on, in numbers and in structure (config/plants/family.yaml).
//
// A plant is the base emulator with a set of knobs applied (ApplyKnobs):
//   gain_1p gain_1n gain_2p gain_2n   scale of drive 1 / 2's gain, with the shaft turning + / -
//   tau_p tau_n                       scale of the shaft's time constant, per direction
//   friction                          scale of every friction: the drives' dead bands and the
//                                     shaft's Coulomb friction
//   friction_on_shaft                 fraction f of each drive's dead band that acts once on the
//                                     shaft instead (Coulomb effort G_1 dz_1 f, G_1 motor 1's gain);
//                                     0: per drive (the calibrated structure), 1: on the shaft
//   stiction                          scale of the breakaway command's excess over motor 1's dead zone
//   command_delay_ticks               ticks of command transport delay added to the base's
//   noise                             scale of the tachometer's noise
//   back_emf                          scale of the speed at which the drives run out of voltage
//   back_emf_sharpness                the smooth minimum's sharpness (low: the drives fade early)
//   brake                             scale of the brake's effort
//   brake_viscous                     1: the eddy-current law (no torque at rest), 0: Coulomb
// A drive whose dead band moves onto the shaft loses the same fraction of its command-map boost
// (the boost is shaped at the dead band's edge).
//
// The family file:
//   family:
//     base: ../emulator.yaml        # relative to the family file
//     seed: 2026
//     samples: 50
//     sample:                       # knob or group: [lo, hi] uniform, or {choices: [...]}
//       drive_gain: [0.8, 1.2]      # groups: drive_gain (the four gains), tau (both)
//       friction_on_shaft: {choices: [0.0, 0.5, 1.0]}
//     corners:                      # named plants: knob or group -> value
//       - {name: strong_shaft, description: "...", set: {drive_gain: 1.07, friction_on_shaft: 1.0}}
// Sampling is seeded: the same file gives the same plants on every machine.

#include <map>
#include <string>
#include <vector>

#include "rigmpc/model/emulator_config.hpp"

namespace rigmpc {

/// Knob name -> value; a knob that is absent keeps the base emulator's value (scales 1, f 0, ...).
using PlantKnobs = std::map<std::string, double>;

struct FamilyPlant {
  std::string name;           // "corner:NAME" or "sample:K"
  std::string description;
  PlantKnobs knobs;
  EmulatorConfig emulator;
};

/// The knob names in documentation order.
const std::vector<std::string>& PlantKnobNames();
/// The base emulator with `knobs` applied; throws std::invalid_argument for an unknown knob.
EmulatorConfig ApplyKnobs(const EmulatorConfig& base, const PlantKnobs& knobs);

struct PlantFamily {
  EmulatorConfig base;
  std::vector<FamilyPlant> plants;  // the corners first, then the samples
  long seed{0};                      // the seed the samples were drawn with
};

/// Reads a family file and draws its plants. `samples_override` >= 0 replaces the file's count,
/// `seed_override` >= 0 the file's seed (another draw of the same ranges; the corners are the same).
/// Throws ConfigError naming the file, line and key.
PlantFamily LoadPlantFamily(const std::string& path, int samples_override = -1, long seed_override = -1);
/// The emulator of one plant of a family by name ("corner:NAME" or "sample:K"); throws
/// std::invalid_argument naming the known corners when there is none.
EmulatorConfig FamilyPlantEmulator(const std::string& path, const std::string& name, long seed_override = -1);

}  // namespace rigmpc
