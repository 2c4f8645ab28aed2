#include "rigmpc/io/rig_node.hpp"

#include <algorithm>
#include <cmath>

namespace rigmpc {
namespace {

std::int64_t SecondsToNs(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

}  // namespace

const char* ToString(RigNodeExit e) noexcept {
  switch (e) {
    case RigNodeExit::kStopRequest: return "stop requested";
    case RigNodeExit::kIdle: return "idle timeout";
    case RigNodeExit::kTransportError: return "device error";
  }
  return "?";
}

RigNode::RigNode(RigEmulator& emulator, std::unique_ptr<FrameTransport> transport, const IoConfig& io,
                 const RigNodeOptions& options)
    : emu_(emulator),
      transport_(std::move(transport)),
      codec_(io),
      io_(io),
      opt_(options),
      ts_ns_(SecondsToNs(emulator.ts())),
      hb_period_ns_(SecondsToNs(io.heartbeat_period)),
      watchdog_ns_(SecondsToNs(emulator.config().heartbeat_timeout)) {}

void RigNode::Open() {
  const std::uint32_t ids[] = {io_.frames.sync_id, io_.frames.commands_id, io_.frames.nmt_id,
                               io_.controller_heartbeat_id()};
  transport_->Open(ids);
  const std::int64_t now = MonotonicNs();
  last_frame_ns_ = now;
  next_step_ns_ = now + ts_ns_;
  held_ = RigCommand{0.0, 0.0, 0.0, false};
  transport_->Send(codec_.EncodeHeartbeat(io_.rig_node, NmtState::kBootUp));
  SetState(NmtState::kPreOperational);
}

void RigNode::SetState(NmtState s) noexcept {
  state_.store(s, std::memory_order_release);
  transport_->Send(codec_.EncodeHeartbeat(io_.rig_node, s));
  next_heartbeat_ns_ = MonotonicNs() + hb_period_ns_;
}

void RigNode::Serve(const DecodedFrame& d, std::int64_t now) noexcept {
  const NmtState st = state();
  switch (d.kind) {
    case FrameKind::kNmt: {
      if (d.node != 0 && d.node != io_.rig_node) break;
      ++stats_.nmt_commands;
      held_ = RigCommand{0.0, 0.0, 0.0, false};
      switch (d.nmt) {
        case NmtCommand::kStart:
          if (st != NmtState::kOperational) {
            if (opt_.reset_on_start) emu_.Reset();
            have_sync_ = false;
            last_cmd_ns_ = now;
            next_step_ns_ = now + ts_ns_;
          }
          SetState(NmtState::kOperational);
          break;
        case NmtCommand::kStop: SetState(NmtState::kStopped); break;
        case NmtCommand::kPreOperational: SetState(NmtState::kPreOperational); break;
        case NmtCommand::kResetNode:
          emu_.Reset();
          have_sync_ = false;
          transport_->Send(codec_.EncodeHeartbeat(io_.rig_node, NmtState::kBootUp));
          SetState(NmtState::kPreOperational);
          break;
        case NmtCommand::kResetCommunication:
          transport_->Send(codec_.EncodeHeartbeat(io_.rig_node, NmtState::kBootUp));
          SetState(NmtState::kPreOperational);
          break;
      }
      break;
    }
    case FrameKind::kHeartbeat:
      if (d.node != io_.controller_node) break;
      last_hb_ns_ = now;
      break;
    case FrameKind::kSync: {
      if (st != NmtState::kOperational) {
        ++stats_.ignored;
        break;
      }
      if (opt_.lockstep && have_sync_) emu_.Step(watchdog_active() ? RigCommand{0.0, 0.0, 0.0, false} : held_);
      have_sync_ = true;
      last_sync_ = d.sync;
      const RigMeasurement m = emu_.Measure();
      SensorPayload p;
      p.speed = m.speed;
      p.pos1 = m.pos1;
      p.pos2 = m.pos2;
      p.status = static_cast<std::uint8_t>((watchdog_active() ? kRigStatusWatchdog : 0) |
                                           (held_.enable ? 0 : kRigStatusDisabled));
      p.sync = d.sync;
      transport_->Send(codec_.EncodeSensors(p));
      ++stats_.syncs;
      syncs_.store(stats_.syncs, std::memory_order_release);
      break;
    }
    case FrameKind::kCommands:
      if (st != NmtState::kOperational) {
        ++stats_.ignored;
        break;
      }
      // A CAN bus has no sender: the counter of the SYNC just answered is what ties a command to
      // the controller that sent that SYNC. Any other counter is a stale, early or forged command.
      if (!have_sync_ || d.commands.sync != last_sync_) {
        ++stats_.stale_commands;
        break;
      }
      ++stats_.commands;
      held_ = d.commands.cmd;
      last_cmd_ns_ = now;
      break;
    default:
      break;
  }
}

void RigNode::Periodic(std::int64_t now) noexcept {
  if (now >= next_heartbeat_ns_) {
    transport_->Send(codec_.EncodeHeartbeat(io_.rig_node, state()));
    next_heartbeat_ns_ += hb_period_ns_;
    if (next_heartbeat_ns_ <= now) next_heartbeat_ns_ = now + hb_period_ns_;
  }
  // The controller is alive while both its heartbeat and its commands keep coming.
  const std::int64_t contact = std::min(last_hb_ns_, last_cmd_ns_);
  last_contact_ns_.store(contact, std::memory_order_release);
  const bool operational = state() == NmtState::kOperational;
  const bool lost = operational && now - contact > watchdog_ns_;
  if (lost && !watchdog_active()) {
    held_ = RigCommand{0.0, 0.0, 0.0, false};
    trip_ns_.store(now, std::memory_order_release);
    watchdog_.store(true, std::memory_order_release);
    ++stats_.watchdog_trips;
  } else if (!lost && watchdog_active() && operational) {
    watchdog_.store(false, std::memory_order_release);
  }
  if (!opt_.lockstep) {
    // Realtime: the shaft moves on by itself, one Ts at a time, with the held command.
    int steps = 0;
    while (now >= next_step_ns_ && steps < 100) {
      emu_.Step(watchdog_active() || !operational ? RigCommand{0.0, 0.0, 0.0, false} : held_);
      next_step_ns_ += ts_ns_;
      ++steps;
    }
    if (now >= next_step_ns_) next_step_ns_ = now + ts_ns_;  // far behind: do not try to catch up
  }
}

std::int64_t RigNode::NextWake(std::int64_t now) const noexcept {
  std::int64_t t = std::min(next_heartbeat_ns_, now + SecondsToNs(0.01));
  if (state() == NmtState::kOperational && !watchdog_active())
    t = std::min(t, std::min(last_hb_ns_, last_cmd_ns_) + watchdog_ns_ + 1);
  if (!opt_.lockstep) t = std::min(t, next_step_ns_);
  return std::max(t, now);
}

bool RigNode::Poll(std::int64_t deadline_ns) noexcept {
  CanFrame f;
  std::int64_t rx = 0;
  const ReceiveStatus r = transport_->Receive(f, deadline_ns, rx);
  const std::int64_t now = MonotonicNs();
  if (r == ReceiveStatus::kError) return false;
  if (r == ReceiveStatus::kFrame) {
    const DecodedFrame d = codec_.Decode(f);
    if (FromController(d)) last_frame_ns_ = now;
    Serve(d, now);
  }
  Periodic(now);
  return true;
}

// What a controller sends. Only these hold off the idle timeout: a node whose peer address is its
// own hears its heartbeat and sensor frames, and would otherwise never be idle.
bool RigNode::FromController(const DecodedFrame& d) const noexcept {
  switch (d.kind) {
    case FrameKind::kSync:
    case FrameKind::kCommands:
    case FrameKind::kNmt: return true;
    case FrameKind::kHeartbeat: return d.node == io_.controller_node;
    default: return false;
  }
}

RigNodeExit RigNode::Run(const std::atomic<bool>& stop) {
  const std::int64_t idle_ns = opt_.idle_exit > 0 ? SecondsToNs(opt_.idle_exit) : 0;
  while (!stop.load(std::memory_order_relaxed)) {
    const std::int64_t now = MonotonicNs();
    if (idle_ns > 0 && now - last_frame_ns_ > idle_ns) return RigNodeExit::kIdle;
    if (!Poll(NextWake(now))) return RigNodeExit::kTransportError;
  }
  return RigNodeExit::kStopRequest;
}

}  // namespace rigmpc
