#include "rigmpc/model/emulator_config.hpp"

namespace rigmpc {
namespace {

// An integer key (a number with a fraction is a wrong type, not silently truncated) in [lo, hi].
int ReadIntInRange(const YamlNode& map, const std::string& key, long lo, long hi) {
  const YamlNode node = map[key];
  const long v = node.AsInt();
  if (v < lo || v > hi)
    node.Fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v));
  return static_cast<int>(v);
}

}  // namespace

EmulatorConfig DefaultEmulatorConfig() {
  // config/emulator.yaml's calibrated values (docs/identify.md).
  EmulatorConfig c;
  c.tau_positive = 1.9875;
  c.tau_negative = 1.9300;
  c.coulomb_effort = 0.3;
  c.quadratic_drag = 0.00351;
  c.saturation_speed = 6.7574;
  c.saturation_stiffness = 34.9522;
  c.saturation_sharpness = 20.0;
  c.drives[0] = {20.885, 25.127, 2.15, -1.494, 1.0551, 1.0303, -0.0044, -0.0055, 0.5682, 0.0211, 0.1407, 10.973};
  c.drives[1] = {23.465, 24.906, 2.4, -2.51, 0.9844, 0.9872, -0.0325, 0.0196, 0.0, 0.0032, 0.1491, 4.0};
  return c;
}

EmulatorConfig ParseEmulatorConfig(const YamlNode& e) {
  e.CheckKeys({"seed", "substeps", "shaft", "saturation", "drives", "tachometer", "position",
               "command_delay_ticks", "heartbeat_timeout", "brake"});
  EmulatorConfig c;
  const long seed = e["seed"].AsInt();
  if (seed < 0) e["seed"].Fail("must be >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  c.substeps = ReadIntInRange(e, "substeps", 1, 1000);

  const YamlNode shaft = e["shaft"];
  shaft.CheckKeys({"tau_positive", "tau_negative", "breakaway_command", "coulomb_effort", "quadratic_drag"});
  c.tau_positive = ReadPositive(shaft, "tau_positive");
  c.tau_negative = ReadPositive(shaft, "tau_negative");
  c.breakaway_command = ReadInRange(shaft, "breakaway_command", 0.0, 10.0);
  c.coulomb_effort = ReadInRange(shaft, "coulomb_effort", 0.0, 10.0);
  c.quadratic_drag = ReadInRange(shaft, "quadratic_drag", 0.0, 1.0);

  const YamlNode sat = e["saturation"];
  sat.CheckKeys({"speed", "stiffness", "sharpness"});
  c.saturation_speed = ReadPositive(sat, "speed");
  c.saturation_stiffness = ReadPositive(sat, "stiffness");
  c.saturation_sharpness = ReadInRange(sat, "sharpness", 0.5, 100.0);

  const auto drives = e["drives"].Items();
  if (drives.size() != 2) e["drives"].Fail("expected 2 drives, got " + std::to_string(drives.size()));
  for (std::size_t i = 0; i < 2; ++i) {
    const YamlNode& d = drives[i];
    d.CheckKeys({"gain_positive", "gain_negative", "reference_speed_positive", "reference_speed_negative",
                 "dead_zone_positive", "dead_zone_negative", "gain_rise_positive", "gain_rise_negative",
                 "boost_positive", "boost_negative", "boost_knee", "boost_sharpness"});
    DriveParams& p = c.drives[i];
    p.gain_positive = ReadPositive(d, "gain_positive");
    p.gain_negative = ReadPositive(d, "gain_negative");
    p.reference_speed_positive = ReadInRange(d, "reference_speed_positive", 0.0, 20.0);
    p.reference_speed_negative = ReadInRange(d, "reference_speed_negative", -20.0, 0.0);
    p.dead_zone_positive = ReadInRange(d, "dead_zone_positive", 0.0, 5.0);
    p.dead_zone_negative = ReadInRange(d, "dead_zone_negative", 0.0, 5.0);
    p.gain_rise_positive = ReadInRange(d, "gain_rise_positive", -0.5, 1.0);
    p.gain_rise_negative = ReadInRange(d, "gain_rise_negative", -0.5, 1.0);
    // The command nonlinearity is optional: without it the drive is a plain dead band.
    p.boost_positive = ReadInRange(d, "boost_positive", 0.0, 5.0, 0.0);
    p.boost_negative = ReadInRange(d, "boost_negative", 0.0, 5.0, 0.0);
    p.boost_knee = ReadInRange(d, "boost_knee", 0.01, 2.5, DriveParams{}.boost_knee);
    p.boost_sharpness = ReadInRange(d, "boost_sharpness", 0.5, 100.0, DriveParams{}.boost_sharpness);
  }

  const YamlNode tach = e["tachometer"];
  tach.CheckKeys({"noise_std", "quantum"});
  c.tach_noise_std = ReadNonNegative(tach, "noise_std");
  c.tach_quantum = ReadNonNegative(tach, "quantum");

  const YamlNode pos = e["position"];
  pos.CheckKeys({"counts_per_volt_second", "noise_counts"});
  c.counts_per_volt_second = ReadPositive(pos, "counts_per_volt_second");
  c.position_noise_counts = ReadNonNegative(pos, "noise_counts");

  if (const auto brake = e.Optional("brake")) {  // optional: the Coulomb law at motor 1's gain
    brake->CheckKeys({"law", "scale", "reference_speed"});
    if (const auto law = brake->Optional("law")) {
      const std::string v = law->AsString();
      if (v == "coulomb") c.brake_law = BrakeLaw::kCoulomb;
      else if (v == "viscous") c.brake_law = BrakeLaw::kViscous;
      else law->Fail("expected coulomb or viscous, got '" + v + "'");
    }
    c.brake_scale = ReadInRange(*brake, "scale", 0.1, 10.0, c.brake_scale);
    c.brake_reference_speed = ReadInRange(*brake, "reference_speed", 0.1, 20.0, c.brake_reference_speed);
  }
  c.command_delay_ticks = ReadIntInRange(e, "command_delay_ticks", 0, 64);
  c.heartbeat_timeout = ReadPositive(e, "heartbeat_timeout");
  return c;
}

}  // namespace rigmpc

namespace rigmpc {
EmulatorConfig LoadEmulatorConfig(const std::string& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.CheckKeys({"emulator"});
  return ParseEmulatorConfig(root["emulator"]);
}
}  // namespace rigmpc
