#include "rigmpc/io/wiring.hpp"

#include <cmath>

namespace rigmpc {
namespace {

Wire ReadWire(const YamlNode& map, const char* key, bool reversible) {
  const auto node = map.Optional(key);
  if (!node) return Wire::kNormal;
  const std::string v = node->AsString();
  if (v == "normal") return Wire::kNormal;
  if (v == "open") return Wire::kOpen;
  if (v == "reversed" && reversible) return Wire::kReversed;
  node->Fail(std::string("must be normal, ") + (reversible ? "reversed or open" : "or open") + ", got '" + v + "'");
}

double Wired(Wire w, double v) noexcept { return w == Wire::kNormal ? v : (w == Wire::kReversed ? -v : 0.0); }

std::int16_t Wired(Wire w, std::int16_t counts) noexcept {
  if (w == Wire::kNormal) return counts;
  return w == Wire::kReversed ? static_cast<std::int16_t>(-static_cast<std::int32_t>(counts)) : std::int16_t{0};
}

}  // namespace

const char* ToString(Wire w) noexcept {
  switch (w) {
    case Wire::kNormal: return "normal";
    case Wire::kReversed: return "reversed";
    case Wire::kOpen: return "open";
  }
  return "?";
}

bool Wiring::normal() const noexcept {
  for (Wire w : {motor1, motor2, brake, tachometer, position1, position2})
    if (w != Wire::kNormal) return false;
  return true;
}

std::string Wiring::Describe() const {
  std::string s;
  const std::pair<const char*, Wire> wires[] = {{"motor1", motor1},         {"motor2", motor2},
                                                {"brake", brake},           {"tachometer", tachometer},
                                                {"position1", position1},   {"position2", position2}};
  for (const auto& [name, w] : wires)
    if (w != Wire::kNormal) s += (s.empty() ? "" : ", ") + std::string(name) + " " + ToString(w);
  return s.empty() ? "normal" : s;
}

Wiring ParseWiring(const YamlNode& n) {
  n.CheckKeys({"motor1", "motor2", "brake", "tachometer", "position1", "position2"});
  Wiring w;
  w.motor1 = ReadWire(n, "motor1", true);
  w.motor2 = ReadWire(n, "motor2", true);
  w.brake = ReadWire(n, "brake", false);
  w.tachometer = ReadWire(n, "tachometer", true);
  w.position1 = ReadWire(n, "position1", true);
  w.position2 = ReadWire(n, "position2", true);
  return w;
}

Wiring LoadWiring(const std::string& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  root.CheckKeys({"wiring"});
  return ParseWiring(root["wiring"]);
}

void ApplyWiring(const Wiring& w, RigCommand& cmd) noexcept {
  cmd.u1 = Wired(w.motor1, cmd.u1);
  cmd.u2 = Wired(w.motor2, cmd.u2);
  cmd.brake = Wired(w.brake, cmd.brake);
}

void ApplyWiring(const Wiring& w, SensorPayload& s) noexcept {
  s.speed = Wired(w.tachometer, s.speed);
  s.pos1 = Wired(w.position1, s.pos1);
  s.pos2 = Wired(w.position2, s.pos2);
}

WiredTransport::WiredTransport(std::unique_ptr<FrameTransport> inner, const Wiring& wiring, const IoConfig& io)
    : inner_(std::move(inner)), wiring_(wiring), codec_(io) {}

bool WiredTransport::Send(const CanFrame& f) noexcept {
  CanFrame out = f;
  if (f.id == codec_.config().frames.sensors_id) {
    const DecodedFrame d = codec_.Decode(f);
    if (d.kind == FrameKind::kSensors) {
      SensorPayload s = d.sensors;
      ApplyWiring(wiring_, s);
      out = codec_.EncodeSensors(s);
    }
  }
  const bool ok = inner_->Send(out);
  stats_ = inner_->stats();
  return ok;
}

ReceiveStatus WiredTransport::Receive(CanFrame& f, std::int64_t deadline_ns, std::int64_t& rx_ns) noexcept {
  const ReceiveStatus r = inner_->Receive(f, deadline_ns, rx_ns);
  stats_ = inner_->stats();
  if (r != ReceiveStatus::kFrame || f.id != codec_.config().frames.commands_id) return r;
  const DecodedFrame d = codec_.Decode(f);
  if (d.kind == FrameKind::kCommands) {
    RigCommand cmd = d.commands.cmd;
    ApplyWiring(wiring_, cmd);
    f = codec_.EncodeCommands(cmd, d.commands.sync);
  }
  return r;
}

}  // namespace rigmpc
