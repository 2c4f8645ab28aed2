#include "rigmpc/model/plant_family.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <stdexcept>

#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {
namespace {

const std::map<std::string, std::vector<std::string>>& Groups() {
  static const std::map<std::string, std::vector<std::string>> groups{
      {"drive_gain", {"gain_1p", "gain_1n", "gain_2p", "gain_2n"}}, {"tau", {"tau_p", "tau_n"}}};
  return groups;
}

// The knobs a family-file key names: itself, or the members of its group.
std::vector<std::string> Expand(const YamlNode& at, const std::string& key) {
  if (const auto g = Groups().find(key); g != Groups().end()) return g->second;
  const auto& names = PlantKnobNames();
  if (std::find(names.begin(), names.end(), key) == names.end()) {
    std::string known;
    for (const auto& n : names) known += " " + n;
    for (const auto& [n, members] : Groups()) known += " " + n;
    at.Fail("unknown knob '" + key + "'; known:" + known);
  }
  return {key};
}

// A value range for one knob: uniform on [lo, hi] or one of a list.
struct Draw {
  std::vector<std::string> knobs;
  double lo{}, hi{};
  std::vector<double> choices;
};

Draw ParseDraw(const YamlNode& spec, const std::string& key) {
  Draw d;
  d.knobs = Expand(spec, key);
  if (spec.IsMap()) {
    spec.CheckKeys({"choices"});
    d.choices = spec["choices"].AsDoubles();
    if (d.choices.empty()) spec["choices"].Fail("needs at least one value");
    return d;
  }
  const std::vector<double> range = spec.AsDoubles();
  if (range.size() != 2 || !(range[0] <= range[1]))
    spec.Fail("expected [lo, hi] with lo <= hi, or {choices: [...]}");
  d.lo = range[0];
  d.hi = range[1];
  return d;
}

// Portable draws: the same numbers from the same seed with any standard library.
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double DrawValue(const Draw& d, std::mt19937_64& rng) {
  if (!d.choices.empty()) return d.choices[static_cast<std::size_t>(rng() % d.choices.size())];
  return d.lo + (d.hi - d.lo) * Uniform01(rng);
}

double Knob(const PlantKnobs& k, const char* name, double fallback) {
  const auto it = k.find(name);
  return it == k.end() ? fallback : it->second;
}

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("plant family: " + what);
}

}  // namespace

const std::vector<std::string>& PlantKnobNames() {
  static const std::vector<std::string> names{
      "gain_1p",  "gain_1n",           "gain_2p", "gain_2n",  "tau_p",           "tau_n",
      "friction", "friction_on_shaft", "stiction", "command_delay_ticks", "noise", "back_emf",
      "back_emf_sharpness", "brake", "brake_viscous"};
  return names;
}

EmulatorConfig ApplyKnobs(const EmulatorConfig& base, const PlantKnobs& knobs) {
  const auto& names = PlantKnobNames();
  for (const auto& [k, v] : knobs) {
    Require(std::find(names.begin(), names.end(), k) != names.end(), "unknown knob '" + k + "'");
    Require(std::isfinite(v), "knob '" + k + "' is not finite");
  }
  EmulatorConfig c = base;
  const double gains[2][2] = {{Knob(knobs, "gain_1p", 1), Knob(knobs, "gain_1n", 1)},
                              {Knob(knobs, "gain_2p", 1), Knob(knobs, "gain_2n", 1)}};
  const double friction = Knob(knobs, "friction", 1);
  const double on_shaft = Knob(knobs, "friction_on_shaft", 0);
  const double stiction = Knob(knobs, "stiction", 1);
  Require(friction >= 0 && on_shaft >= 0 && on_shaft <= 1 && stiction >= 0, "friction knobs out of range");
  for (std::size_t i = 0; i < 2; ++i) {
    DriveParams& d = c.drives[i];
    Require(gains[i][0] > 0 && gains[i][1] > 0, "drive gains must be > 0");
    d.gain_positive *= gains[i][0];
    d.gain_negative *= gains[i][1];
    d.dead_zone_positive *= friction;
    d.dead_zone_negative *= friction;
  }
  // Stiction: the breakaway's excess over motor 1's dead zone, scaled (before the dead band moves).
  const double dz1 = 0.5 * (c.drives[0].dead_zone_positive + c.drives[0].dead_zone_negative);
  const double excess = std::max(base.breakaway_command - 0.5 * (base.drives[0].dead_zone_positive +
                                                                   base.drives[0].dead_zone_negative),
                                 0.0);
  c.breakaway_command = dz1 + stiction * excess;
  // Friction on the shaft: the fraction f of motor 1's dead band, at motor 1's gain, acts once.
  // The drives need voltage headroom for that friction too: the saturation speed moves up by what it
  // costs, so that one drive alone still saturates where the base emulator's does.
  const DriveParams& m1 = c.drives[0];
  const double shaft_coulomb =
      on_shaft * 0.5 * (m1.gain_positive * m1.dead_zone_positive + m1.gain_negative * m1.dead_zone_negative);
  c.coulomb_effort = base.coulomb_effort * friction + shaft_coulomb;
  c.saturation_speed += shaft_coulomb / c.saturation_stiffness;
  for (DriveParams& d : c.drives) {
    d.dead_zone_positive *= 1 - on_shaft;
    d.dead_zone_negative *= 1 - on_shaft;
    d.boost_positive *= 1 - on_shaft;
    d.boost_negative *= 1 - on_shaft;
  }
  const double tau_p = Knob(knobs, "tau_p", 1), tau_n = Knob(knobs, "tau_n", 1);
  Require(tau_p > 0 && tau_n > 0, "tau scales must be > 0");
  c.tau_positive *= tau_p;
  c.tau_negative *= tau_n;
  // Added to the base's delay, as every other knob is relative to the base: a family around an
  // emulator that is two ticks late draws plants two ticks late or later.
  const double delay = Knob(knobs, "command_delay_ticks", 0);
  Require(delay >= 0 && delay <= 8 && delay == std::floor(delay), "command_delay_ticks must be an integer in [0, 8]");
  Require(base.command_delay_ticks + delay <= RigEmulator::kMaxDelayTicks,
          "command_delay_ticks: the base's delay plus this is past the emulator's " +
              std::to_string(RigEmulator::kMaxDelayTicks) + " ticks");
  c.command_delay_ticks = base.command_delay_ticks + static_cast<int>(delay);
  const double noise = Knob(knobs, "noise", 1), back_emf = Knob(knobs, "back_emf", 1), brake = Knob(knobs, "brake", 1);
  Require(noise >= 0 && back_emf > 0 && brake > 0, "noise, back_emf and brake scales out of range");
  c.tach_noise_std *= noise;
  c.saturation_speed = back_emf * (c.saturation_speed - shaft_coulomb / c.saturation_stiffness) +
                       shaft_coulomb / c.saturation_stiffness;
  c.saturation_sharpness = Knob(knobs, "back_emf_sharpness", base.saturation_sharpness);
  Require(c.saturation_sharpness >= 0.5 && c.saturation_sharpness <= 100, "back_emf_sharpness must be in [0.5, 100]");
  c.brake_scale *= brake;
  const double viscous = Knob(knobs, "brake_viscous", base.brake_law == BrakeLaw::kViscous ? 1 : 0);
  c.brake_law = viscous >= 0.5 ? BrakeLaw::kViscous : BrakeLaw::kCoulomb;
  return c;
}

PlantFamily LoadPlantFamily(const std::string& path, int samples_override, long seed_override) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.CheckKeys({"family"});
  const YamlNode f = root["family"];
  f.CheckKeys({"description", "base", "seed", "samples", "sample", "corners"});
  const YamlNode base_node = f["base"];
  const std::filesystem::path base_path = std::filesystem::path(path).parent_path() / base_node.AsString();
  PlantFamily family;
  family.base = LoadEmulatorConfig(base_path.string());
  long seed = f["seed"].AsInt();
  if (seed < 0) f["seed"].Fail("must be >= 0");
  if (seed_override >= 0) seed = seed_override;
  family.seed = seed;
  long samples = f["samples"].AsInt();
  if (samples < 0 || samples > 10000) f["samples"].Fail("must be in [0, 10000]");
  if (samples_override >= 0) samples = samples_override;

  auto apply = [&](const YamlNode& at, FamilyPlant& p) {
    try {
      p.emulator = ApplyKnobs(family.base, p.knobs);
    } catch (const std::invalid_argument& e) {
      at.Fail(e.what());
    }
  };
  if (const auto corners = f.Optional("corners")) {
    for (const YamlNode& c : corners->Items()) {
      c.CheckKeys({"name", "description", "set"});
      FamilyPlant p;
      p.name = "corner:" + c["name"].AsString();
      if (const auto d = c.Optional("description")) p.description = d->AsString();
      const YamlNode set = c["set"];
      for (const std::string& key : set.Keys())
        for (const std::string& knob : Expand(set[key], key)) p.knobs[knob] = set[key].AsDouble();
      apply(set, p);
      p.emulator.seed = family.base.seed + 100 + family.plants.size();
      family.plants.push_back(std::move(p));
    }
  }
  std::vector<Draw> draws;
  if (const auto sample = f.Optional("sample"))
    for (const std::string& key : sample->Keys()) draws.push_back(ParseDraw((*sample)[key], key));
  for (long k = 0; k < samples; ++k) {
    // One stream per sample: plant k is the same whatever the number of samples.
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed) * 1000003u + static_cast<std::uint64_t>(k));
    FamilyPlant p;
    p.name = "sample:" + std::to_string(k);
    for (const Draw& d : draws)
      for (const std::string& knob : d.knobs) p.knobs[knob] = DrawValue(d, rng);
    apply(f, p);
    p.emulator.seed = family.base.seed + 1000 + static_cast<std::uint64_t>(k);
    family.plants.push_back(std::move(p));
  }
  return family;
}

EmulatorConfig FamilyPlantEmulator(const std::string& path, const std::string& name, long seed_override) {
  int samples = 0;
  if (name.rfind("sample:", 0) == 0) {
    try {
      samples = std::stoi(name.substr(7)) + 1;
    } catch (const std::exception&) {
      throw std::invalid_argument("plant family: '" + name + "' is not sample:K");
    }
    if (samples < 1 || samples > 10000) throw std::invalid_argument("plant family: '" + name + "' is out of range");
  }
  const PlantFamily family = LoadPlantFamily(path, samples, seed_override);
  std::string known;
  for (const FamilyPlant& p : family.plants) {
    if (p.name == name) return p.emulator;
    if (p.name.rfind("corner:", 0) == 0) known += " " + p.name;
  }
  throw std::invalid_argument(path + ": no plant '" + name + "' (corners:" + known + "; or sample:K)");
}

}  // namespace rigmpc
