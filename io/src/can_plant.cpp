#include "rigmpc/io/can_plant.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace rigmpc {
namespace {

std::int64_t SecondsToNs(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

}  // namespace

CanProtocolPlant::CanProtocolPlant(std::unique_ptr<FrameTransport> transport, const IoConfig& io, double ts,
                                   double reply_timeout)
    : transport_(std::move(transport)),
      codec_(io),
      io_(io),
      ts_(ts),
      reply_timeout_ns_(SecondsToNs(reply_timeout)),
      hb_period_ns_(SecondsToNs(io.heartbeat_period)),
      hb_timeout_ns_(SecondsToNs(io.heartbeat_timeout)),
      state_persistence_ns_(SecondsToNs(io.rig_state_persistence)),
      bus_off_timeout_ns_(SecondsToNs(io.bus_off_timeout)) {
  if (!transport_) throw std::invalid_argument("CanProtocolPlant: no transport");
  if (!(ts > 0) || !(reply_timeout > 0)) throw std::invalid_argument("CanProtocolPlant: ts and reply timeout must be > 0");
}

CanProtocolPlant::~CanProtocolPlant() { Stop(); }

void CanProtocolPlant::SetFault(const char* fmt, ...) noexcept {
  if (has_fault_) return;  // the first fault is the cause
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(fault_, sizeof(fault_), fmt, args);
  va_end(args);
  has_fault_ = true;
}

std::string CanProtocolPlant::fault() const {
  if (!has_fault_) return {};
  return std::string(transport_->name()) + ": " + fault_;
}

void CanProtocolPlant::Start() {
  const std::uint32_t ids[] = {io_.frames.sensors_id, io_.rig_heartbeat_id(), io_.frames.emcy_id};
  transport_->Open(ids);
  stats_ = {};
  has_fault_ = false;
  fault_[0] = '\0';
  bus_off_ = false;
  rig_state_ = NmtState::kBootUp;
  non_operational_since_ns_ = -1;

  // NMT start, then wait for the rig's heartbeat to report operational.
  const std::int64_t t0 = MonotonicNs();
  const std::int64_t deadline = t0 + SecondsToNs(io_.start_timeout);
  transport_->Send(codec_.EncodeHeartbeat(io_.controller_node, NmtState::kOperational));
  transport_->Send(codec_.EncodeNmt(NmtCommand::kStart, io_.rig_node));
  std::int64_t next_nmt = t0 + SecondsToNs(0.05);
  bool heard = false;
  for (;;) {
    CanFrame f;
    std::int64_t rx = 0;
    const std::int64_t wait_until = std::min(deadline, next_nmt);
    const ReceiveStatus r = transport_->Receive(f, wait_until, rx);
    const std::int64_t now = MonotonicNs();
    if (r == ReceiveStatus::kError) {
      const int e = transport_->stats().last_errno;
      transport_->Close();
      throw std::runtime_error(transport_->name() + ": receive failed: " + std::strerror(e));
    }
    if (r == ReceiveStatus::kFrame) {
      const DecodedFrame d = codec_.Decode(f);
      if (d.kind == FrameKind::kHeartbeat && d.node == io_.rig_node) {
        heard = true;
        rig_state_ = d.state;
        last_rig_heartbeat_ns_ = rx;
        if (d.state == NmtState::kOperational) break;
      } else if (d.kind == FrameKind::kEmcy && d.emcy.code != 0) {
        char buf[96];
        std::snprintf(buf, sizeof(buf), "rig EMCY 0x%04X (error register 0x%02X) during start", d.emcy.code,
                      d.emcy.error_register);
        transport_->Close();
        throw std::runtime_error(transport_->name() + ": " + buf);
      }
    }
    if (now >= deadline) {
      transport_->Close();
      char buf[64];
      std::snprintf(buf, sizeof(buf), "rig node 0x%02X", io_.rig_node);
      throw std::runtime_error(transport_->name() + ": " + buf + " did not become operational within " +
                               std::to_string(io_.start_timeout) + " s (" +
                               (heard ? std::string("its heartbeat says ") + ToString(rig_state_)
                                      : std::string("no heartbeat heard: is `rigmpc emulate` or the rig running?")) +
                               ")");
    }
    if (now >= next_nmt) {  // NMT is unconfirmed: repeat it until the heartbeat confirms
      transport_->Send(codec_.EncodeNmt(NmtCommand::kStart, io_.rig_node));
      next_nmt = now + SecondsToNs(0.05);
    }
  }
  next_heartbeat_ns_ = MonotonicNs() + hb_period_ns_;
  started_ = true;
}

void CanProtocolPlant::Serve(const DecodedFrame& d, std::int64_t rx_ns) noexcept {
  switch (d.kind) {
    case FrameKind::kHeartbeat:
      if (d.node != io_.rig_node) break;
      ++stats_.rig_heartbeats;
      last_rig_heartbeat_ns_ = rx_ns;
      rig_state_ = d.state;
      // One heartbeat is not a state: a fault needs it to last (Periodic), so that a single
      // spurious or forged frame is counted and the rig's next heartbeat clears it.
      if (d.state == NmtState::kOperational) {
        non_operational_since_ns_ = -1;
      } else {
        ++stats_.non_operational_heartbeats;
        if (non_operational_since_ns_ < 0) non_operational_since_ns_ = rx_ns;
      }
      break;
    case FrameKind::kEmcy:
      if (d.emcy.code == 0) break;  // "error reset / no error"
      ++stats_.emcy;
      SetFault("rig EMCY 0x%04X (error register 0x%02X, vendor %02X %02X %02X %02X %02X)", d.emcy.code,
               d.emcy.error_register, d.emcy.vendor[0], d.emcy.vendor[1], d.emcy.vendor[2], d.emcy.vendor[3],
               d.emcy.vendor[4]);
      break;
    case FrameKind::kError:
      ++stats_.error_frames;
      if (d.error_class & kCanErrBusOff) {
        if (!bus_off_) {
          bus_off_ = true;
          bus_off_since_ns_ = rx_ns;
          ++stats_.bus_off_events;
        }
      }
      if (d.error_class & kCanErrRestarted) {
        if (bus_off_) ++stats_.restarts;
        bus_off_ = false;
      }
      break;
    default:
      break;
  }
}

void CanProtocolPlant::Periodic(std::int64_t now) noexcept {
  if (now >= next_heartbeat_ns_) {
    if (transport_->Send(codec_.EncodeHeartbeat(io_.controller_node, NmtState::kOperational))) ++stats_.heartbeats_sent;
    next_heartbeat_ns_ += hb_period_ns_;
    if (next_heartbeat_ns_ <= now) next_heartbeat_ns_ = now + hb_period_ns_;
  }
  if (started_ && non_operational_since_ns_ >= 0 && now - non_operational_since_ns_ >= state_persistence_ns_)
    SetFault("rig node 0x%02X left the operational state (now %s) for %.0f ms", io_.rig_node, ToString(rig_state_),
             static_cast<double>(now - non_operational_since_ns_) * 1e-6);
  if (now - last_rig_heartbeat_ns_ > hb_timeout_ns_)
    SetFault("no heartbeat from rig node 0x%02X for %.0f ms", io_.rig_node,
             static_cast<double>(now - last_rig_heartbeat_ns_) * 1e-6);
  if (bus_off_ && now - bus_off_since_ns_ > bus_off_timeout_ns_)
    SetFault("bus-off, not restarted within %.0f ms (set `ip link set DEV type can restart-ms 100`)",
             static_cast<double>(bus_off_timeout_ns_) * 1e-6);
}

PlantSample CanProtocolPlant::Read(long k) noexcept {
  PlantSample s;
  s.m.t = static_cast<double>(k) * ts_;
  s.status = SampleStatus::kMissing;
  if (!started_) return s;

  const std::uint8_t counter = codec_.SyncCounter(k);
  last_counter_ = counter;
  const std::int64_t t_sync = MonotonicNs();
  last_sync_ns_ = t_sync;
  if (transport_->Send(codec_.EncodeSync(counter))) ++stats_.syncs;
  const std::int64_t deadline = t_sync + reply_timeout_ns_;
  bool invalid_seen = false;
  for (;;) {
    CanFrame f;
    std::int64_t rx = 0;
    const ReceiveStatus r = transport_->Receive(f, deadline, rx);
    if (r == ReceiveStatus::kTimeout) break;
    if (r == ReceiveStatus::kError) {
      SetFault("receive failed (errno %d: %s)", transport_->stats().last_errno,
               std::strerror(transport_->stats().last_errno));
      break;
    }
    const DecodedFrame d = codec_.Decode(f);
    if (d.kind == FrameKind::kSensors) {
      if (d.sensors.sync != counter) {
        ++stats_.stale_replies;
        continue;
      }
      // A reply that was already queued when the SYNC went out cannot answer it: frames pre-sent
      // for every counter would otherwise win the race against the rig's reply.
      if (rx < t_sync) {
        ++stats_.early_replies;
        continue;
      }
      s.m.speed = d.sensors.speed;
      s.m.pos1 = d.sensors.pos1;
      s.m.pos2 = d.sensors.pos2;
      s.rig_status = d.sensors.status;
      s.receive_ns = rx;
      s.status = SampleStatus::kFresh;
      break;
    }
    if (d.kind == FrameKind::kRejected && d.rejected_kind == FrameKind::kSensors) {
      invalid_seen = true;
      continue;
    }
    Serve(d, rx);
  }
  if (s.status != SampleStatus::kFresh && invalid_seen) s.status = SampleStatus::kInvalid;
  switch (s.status) {
    case SampleStatus::kFresh: ++stats_.fresh; break;
    case SampleStatus::kMissing: ++stats_.missing; break;
    case SampleStatus::kInvalid: ++stats_.invalid; break;
  }
  Periodic(MonotonicNs());
  return s;
}

void CanProtocolPlant::Write(long k, const RigCommand& cmd) noexcept {
  if (!started_) return;
  const std::uint8_t counter = codec_.SyncCounter(k);
  transport_->Send(codec_.EncodeCommands(cmd, counter));
  // Serve what arrived meanwhile (heartbeats, EMCY, error frames) without waiting.
  for (int i = 0; i < 16; ++i) {
    CanFrame f;
    std::int64_t rx = 0;
    if (transport_->Receive(f, 0, rx) != ReceiveStatus::kFrame) break;
    const DecodedFrame d = codec_.Decode(f);
    if (d.kind == FrameKind::kSensors) {
      ++stats_.stale_replies;
      continue;
    }
    Serve(d, rx);
  }
  Periodic(MonotonicNs());
}

void CanProtocolPlant::Stop() noexcept {
  if (!transport_->is_open()) {
    started_ = false;
    return;
  }
  if (started_) {
    transport_->Send(codec_.EncodeCommands(RigCommand{0.0, 0.0, 0.0, false}, last_counter_));
    transport_->Send(codec_.EncodeNmt(NmtCommand::kStop, io_.rig_node));
  }
  started_ = false;
  transport_->Close();
}

}  // namespace rigmpc
