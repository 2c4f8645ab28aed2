#include "rigmpc/model/emulator_config.hpp"

namespace rigmpc {

EmulatorConfig DefaultEmulatorConfig() {
  EmulatorConfig c;
  c.drives[0] = {24.88, 24.31, 2.15, -1.494, 1.0436, 1.0385};
  c.drives[1] = {19.51, 26.86, 2.4, -2.51, 0.977, 1.0066};
  return c;
}

EmulatorConfig ParseEmulatorConfig(const YamlNode& e) {
  e.CheckKeys({"seed", "substeps", "shaft", "saturation", "drives", "tachometer", "position",
               "command_delay_ticks", "heartbeat_timeout"});
  EmulatorConfig c;
  const long seed = e["seed"].AsInt();
  if (seed < 0) e["seed"].Fail("must be >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  c.substeps = static_cast<int>(ReadInRange(e, "substeps", 1, 1000));

  const YamlNode shaft = e["shaft"];
  shaft.CheckKeys({"tau_positive", "tau_negative", "gain_rise_per_volt", "breakaway_command"});
  c.tau_positive = ReadPositive(shaft, "tau_positive");
  c.tau_negative = ReadPositive(shaft, "tau_negative");
  c.gain_rise_per_volt = ReadInRange(shaft, "gain_rise_per_volt", 0.0, 1.0);
  c.breakaway_command = ReadInRange(shaft, "breakaway_command", 0.0, 10.0);

  const YamlNode sat = e["saturation"];
  sat.CheckKeys({"speed", "stiffness"});
  c.saturation_speed = ReadPositive(sat, "speed");
  c.saturation_stiffness = ReadPositive(sat, "stiffness");

  const auto drives = e["drives"].Items();
  if (drives.size() != 2) e["drives"].Fail("expected 2 drives, got " + std::to_string(drives.size()));
  for (std::size_t i = 0; i < 2; ++i) {
    const YamlNode& d = drives[i];
    d.CheckKeys({"gain_positive", "gain_negative", "reference_speed_positive", "reference_speed_negative",
                 "dead_zone_positive", "dead_zone_negative"});
    DriveParams& p = c.drives[i];
    p.gain_positive = ReadPositive(d, "gain_positive");
    p.gain_negative = ReadPositive(d, "gain_negative");
    p.reference_speed_positive = ReadInRange(d, "reference_speed_positive", 0.0, 20.0);
    p.reference_speed_negative = ReadInRange(d, "reference_speed_negative", -20.0, 0.0);
    p.dead_zone_positive = ReadInRange(d, "dead_zone_positive", 0.0, 5.0);
    p.dead_zone_negative = ReadInRange(d, "dead_zone_negative", 0.0, 5.0);
  }

  const YamlNode tach = e["tachometer"];
  tach.CheckKeys({"noise_std", "quantum"});
  c.tach_noise_std = ReadNonNegative(tach, "noise_std");
  c.tach_quantum = ReadNonNegative(tach, "quantum");

  const YamlNode pos = e["position"];
  pos.CheckKeys({"counts_per_volt_second", "noise_counts"});
  c.counts_per_volt_second = ReadPositive(pos, "counts_per_volt_second");
  c.position_noise_counts = ReadNonNegative(pos, "noise_counts");

  c.command_delay_ticks = static_cast<int>(ReadInRange(e, "command_delay_ticks", 0, 64));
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
