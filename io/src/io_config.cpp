#include "rigmpc/io/io_config.hpp"

#include "rigmpc/model/hard_limits.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>
#include <vector>

namespace rigmpc {
namespace {

std::uint32_t ReadCobId(const YamlNode& map, const std::string& key, std::uint32_t fallback) {
  const auto node = map.Optional(key);
  if (!node) return fallback;
  const long v = node->AsInt();
  if (v < 0 || v > 0x7FF) node->Fail("must be an 11-bit COB-ID in [0x000, 0x7FF], got " + std::to_string(v));
  return static_cast<std::uint32_t>(v);
}

int ReadIntIn(const YamlNode& map, const std::string& key, long lo, long hi, int fallback) {
  const auto node = map.Optional(key);
  if (!node) return fallback;
  const long v = node->AsInt();
  if (v < lo || v > hi)
    node->Fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v));
  return static_cast<int>(v);
}

FieldType ParseFieldType(const YamlNode& node) {
  const std::string s = node.AsString();
  for (FieldType t : {FieldType::kUint8, FieldType::kInt8, FieldType::kUint16, FieldType::kInt16,
                      FieldType::kUint32, FieldType::kInt32})
    if (s == ToString(t)) return t;
  node.Fail("must be one of uint8, int8, uint16, int16, uint32, int32, got '" + s + "'");
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// `hard` > 0: the field's range must lie within [-hard, hard] (a hard limit, hard_limits.hpp).
void ParseField(const YamlNode& fields, const std::string& key, FieldSpec& f, double hard = 0.0,
                const char* what = "") {
  const auto node = fields.Optional(key);
  if (!node) return;
  node->CheckKeys({"offset", "type", "scale", "range"});
  f.offset = ReadIntIn(*node, "offset", 0, 7, f.offset);
  if (const auto t = node->Optional("type")) f.type = ParseFieldType(*t);
  if (const auto s = node->Optional("scale")) {
    f.scale = s->AsDouble();
    if (!(f.scale != 0.0)) s->Fail("must not be 0");
  }
  if (const auto r = node->Optional("range")) {
    const auto v = r->AsDoubles();
    if (v.size() != 2 || !(v[0] <= v[1])) r->Fail("expected [min, max] with min <= max");
    if (hard > 0 && (v[0] < -hard || v[1] > hard))
      r->Fail(std::string("must lie within ") + what + " [-" + Num(hard) + ", " + Num(hard) + "], got [" + Num(v[0]) +
              ", " + Num(v[1]) + "]");
    f.min = v[0];
    f.max = v[1];
  }
}

void CheckHardRange(const std::string& where, const char* field, const FieldSpec& f, double hard) {
  if (f.min < -hard || f.max > hard)
    throw ConfigError(where + ": frames.commands." + field + ": the range [" + Num(f.min) + ", " + Num(f.max) +
                      "] exceeds the hard limit [-" + Num(hard) + ", " + Num(hard) + "]");
}

struct NamedField {
  const char* name;
  const FieldSpec* spec;
};

void CheckFrame(const std::string& where, const char* frame, int len, std::initializer_list<NamedField> fields) {
  unsigned used = 0;
  for (const NamedField& nf : fields) {
    const int bytes = FieldBytes(nf.spec->type);
    if (nf.spec->offset < 0 || nf.spec->offset + bytes > len)
      throw ConfigError(where + ": frames." + frame + "." + nf.name + ": bytes [" +
                        std::to_string(nf.spec->offset) + ", " + std::to_string(nf.spec->offset + bytes) +
                        ") do not fit the frame's " + std::to_string(len) + " bytes");
    const unsigned mask = ((1U << bytes) - 1U) << nf.spec->offset;
    if (used & mask)
      throw ConfigError(where + ": frames." + frame + "." + nf.name + ": overlaps another field");
    used |= mask;
  }
}

}  // namespace

int FieldBytes(FieldType t) noexcept {
  switch (t) {
    case FieldType::kUint8:
    case FieldType::kInt8: return 1;
    case FieldType::kUint16:
    case FieldType::kInt16: return 2;
    case FieldType::kUint32:
    case FieldType::kInt32: return 4;
  }
  return 0;
}

const char* ToString(FieldType t) noexcept {
  switch (t) {
    case FieldType::kUint8: return "uint8";
    case FieldType::kInt8: return "int8";
    case FieldType::kUint16: return "uint16";
    case FieldType::kInt16: return "int16";
    case FieldType::kUint32: return "uint32";
    case FieldType::kInt32: return "int32";
  }
  return "?";
}

void ValidateFrameMap(const FrameMap& m, const std::string& where) {
  CheckFrame(where, "sync", m.sync_len, {{"counter", &m.sync_counter}});
  CheckFrame(where, "sensors", m.sensors_len,
             {{"speed", &m.speed}, {"pos1", &m.pos1}, {"pos2", &m.pos2}, {"status", &m.status},
              {"sync", &m.sensors_sync}});
  CheckFrame(where, "commands", m.commands_len,
             {{"u1", &m.u1}, {"u2", &m.u2}, {"brake", &m.brake}, {"flags", &m.flags}, {"sync", &m.commands_sync}});
  CheckHardRange(where, "u1", m.u1, kDriveRating);
  CheckHardRange(where, "u2", m.u2, kDriveRating);
  CheckHardRange(where, "brake", m.brake, kBrakeRating);
  if (m.enable_bit < 0 || m.enable_bit >= 8 * FieldBytes(m.flags.type))
    throw ConfigError(where + ": frames.commands.enable_bit: outside the flags field");
  const std::vector<std::pair<const char*, std::uint32_t>> ids = {
      {"sync", m.sync_id}, {"sensors", m.sensors_id}, {"commands", m.commands_id}, {"nmt", m.nmt_id},
      {"emcy", m.emcy_id}};
  for (std::size_t i = 0; i < ids.size(); ++i)
    for (std::size_t j = i + 1; j < ids.size(); ++j)
      if (ids[i].second == ids[j].second)
        throw ConfigError(where + ": frames." + ids[j].first + ".id: COB-ID 0x" + std::to_string(ids[j].second) +
                          " is also the id of frames." + ids[i].first);
}

IoConfig ParseIoConfig(const YamlNode& io) {
  io.CheckKeys({"rig_node", "controller_node", "reply_timeout", "lockstep_reply_timeout", "heartbeat_period",
                "heartbeat_timeout", "rig_state_persistence", "start_timeout", "bus_off_timeout", "udp", "frames"});
  IoConfig c;
  c.rig_node = static_cast<std::uint8_t>(ReadIntIn(io, "rig_node", 1, 127, c.rig_node));
  c.controller_node = static_cast<std::uint8_t>(ReadIntIn(io, "controller_node", 1, 127, c.controller_node));
  if (c.rig_node == c.controller_node) io["controller_node"].Fail("must differ from rig_node");
  c.reply_timeout = ReadInRange(io, "reply_timeout", 1e-5, 1.0, c.reply_timeout);
  c.lockstep_reply_timeout = ReadInRange(io, "lockstep_reply_timeout", 1e-5, 10.0, c.lockstep_reply_timeout);
  c.heartbeat_period = ReadInRange(io, "heartbeat_period", 1e-3, 10.0, c.heartbeat_period);
  c.heartbeat_timeout = ReadInRange(io, "heartbeat_timeout", 1e-3, 60.0, c.heartbeat_timeout);
  if (c.heartbeat_timeout <= c.heartbeat_period)
    (io.Has("heartbeat_timeout") ? io["heartbeat_timeout"] : io).Fail("heartbeat_timeout must exceed heartbeat_period");
  c.rig_state_persistence = std::min(c.rig_state_persistence, c.heartbeat_timeout);
  c.rig_state_persistence = ReadInRange(io, "rig_state_persistence", 0.0, c.heartbeat_timeout, c.rig_state_persistence);
  c.start_timeout = ReadInRange(io, "start_timeout", 1e-3, 60.0, c.start_timeout);
  c.bus_off_timeout = ReadInRange(io, "bus_off_timeout", 0.0, 60.0, c.bus_off_timeout);
  if (const auto udp = io.Optional("udp")) {
    udp->CheckKeys({"controller", "rig"});
    if (udp->Has("controller")) c.udp_controller = (*udp)["controller"].AsString();
    if (udp->Has("rig")) c.udp_rig = (*udp)["rig"].AsString();
  }
  if (const auto frames = io.Optional("frames")) {
    frames->CheckKeys({"sync", "sensors", "commands", "heartbeat", "nmt", "emcy"});
    FrameMap& m = c.frames;
    if (const auto f = frames->Optional("sync")) {
      f->CheckKeys({"id", "len", "fields"});
      m.sync_id = ReadCobId(*f, "id", m.sync_id);
      m.sync_len = ReadIntIn(*f, "len", 1, 8, m.sync_len);
      if (const auto fl = f->Optional("fields")) {
        fl->CheckKeys({"counter"});
        ParseField(*fl, "counter", m.sync_counter);
      }
    }
    if (const auto f = frames->Optional("sensors")) {
      f->CheckKeys({"id", "len", "fields"});
      m.sensors_id = ReadCobId(*f, "id", m.sensors_id);
      m.sensors_len = ReadIntIn(*f, "len", 1, 8, m.sensors_len);
      if (const auto fl = f->Optional("fields")) {
        fl->CheckKeys({"speed", "pos1", "pos2", "status", "sync"});
        ParseField(*fl, "speed", m.speed);
        ParseField(*fl, "pos1", m.pos1);
        ParseField(*fl, "pos2", m.pos2);
        ParseField(*fl, "status", m.status);
        ParseField(*fl, "sync", m.sensors_sync);
      }
    }
    if (const auto f = frames->Optional("commands")) {
      f->CheckKeys({"id", "len", "fields", "enable_bit"});
      m.commands_id = ReadCobId(*f, "id", m.commands_id);
      m.commands_len = ReadIntIn(*f, "len", 1, 8, m.commands_len);
      m.enable_bit = ReadIntIn(*f, "enable_bit", 0, 31, m.enable_bit);
      if (const auto fl = f->Optional("fields")) {
        fl->CheckKeys({"u1", "u2", "brake", "flags", "sync"});
        ParseField(*fl, "u1", m.u1, kDriveRating, "the drive rating");
        ParseField(*fl, "u2", m.u2, kDriveRating, "the drive rating");
        ParseField(*fl, "brake", m.brake, kBrakeRating, "the brake rating");
        ParseField(*fl, "flags", m.flags);
        ParseField(*fl, "sync", m.commands_sync);
      }
    }
    if (const auto f = frames->Optional("heartbeat")) {
      f->CheckKeys({"base"});
      m.heartbeat_base = ReadCobId(*f, "base", m.heartbeat_base);
    }
    if (const auto f = frames->Optional("nmt")) {
      f->CheckKeys({"id"});
      m.nmt_id = ReadCobId(*f, "id", m.nmt_id);
    }
    if (const auto f = frames->Optional("emcy")) {
      f->CheckKeys({"id", "len"});
      m.emcy_id = ReadCobId(*f, "id", m.emcy_id);
      m.emcy_len = ReadIntIn(*f, "len", 3, 8, m.emcy_len);
    }
    const std::string where = frames->file() + ":" + std::to_string(frames->line()) + ":" +
                              std::to_string(frames->column()) + ": " + frames->path();
    ValidateFrameMap(m, where);
    for (std::uint32_t hb : {c.controller_heartbeat_id(), c.rig_heartbeat_id()})
      for (std::uint32_t id : {m.sync_id, m.sensors_id, m.commands_id, m.nmt_id, m.emcy_id})
        if (hb == id) throw ConfigError(where + ": a heartbeat COB-ID (base + node id) collides with another frame");
  }
  return c;
}

IoConfig IoConfigOf(const YamlNode& root) {
  const auto io = root.Optional("io");
  return io ? ParseIoConfig(*io) : IoConfig{};
}

LoggerConfig LoggerConfigOf(const YamlNode& root) {
  const auto logger = root.Optional("logger");
  return logger ? ParseLoggerConfig(*logger) : LoggerConfig{};
}

LoggerConfig ParseLoggerConfig(const YamlNode& logger) {
  logger.CheckKeys({"ring_capacity", "drain_period"});
  LoggerConfig c;
  c.ring_capacity = ReadIntIn(logger, "ring_capacity", 16, 1 << 24, c.ring_capacity);
  c.drain_period = ReadInRange(logger, "drain_period", 1e-4, 1.0, c.drain_period);
  return c;
}

}  // namespace rigmpc
