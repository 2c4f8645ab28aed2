#include "check_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/io/io_config.hpp"

namespace rigmpc::app {

// Passes every frame but the controller's heartbeat while muted.
class HeartbeatGate final : public FrameTransport {
 public:
  HeartbeatGate(std::unique_ptr<FrameTransport> inner, std::uint32_t heartbeat_id)
      : inner_(std::move(inner)), heartbeat_id_(heartbeat_id) {}
  void Open(std::span<const std::uint32_t> ids) override { inner_->Open(ids); }
  bool Send(const CanFrame& f) noexcept override {
    if (muted_ && f.id == heartbeat_id_) return true;
    const bool ok = inner_->Send(f);
    stats_ = inner_->stats();
    return ok;
  }
  ReceiveStatus Receive(CanFrame& f, std::int64_t deadline_ns, std::int64_t& rx_ns) noexcept override {
    const ReceiveStatus r = inner_->Receive(f, deadline_ns, rx_ns);
    stats_ = inner_->stats();
    return r;
  }
  void Close() noexcept override { inner_->Close(); }
  bool is_open() const noexcept override { return inner_->is_open(); }
  const std::string& name() const noexcept override { return inner_->name(); }
  void set_muted(bool m) noexcept { muted_ = m; }

 private:
  std::unique_ptr<FrameTransport> inner_;
  std::uint32_t heartbeat_id_;
  bool muted_{false};
};

HeartbeatWatch WatchHeartbeat(const std::string& spec, const IoConfig& io, double seconds) {
  std::unique_ptr<FrameTransport> t = MakeTransport(spec, io.udp_controller, io.udp_rig);
  const std::uint32_t ids[] = {io.rig_heartbeat_id(), io.frames.emcy_id};
  t->Open(ids);
  FrameCodec codec(io);
  HeartbeatWatch w;
  std::vector<std::int64_t> times;
  const std::int64_t end = MonotonicNs() + static_cast<std::int64_t>(seconds * 1e9);
  for (;;) {
    CanFrame f;
    std::int64_t rx = 0;
    const ReceiveStatus r = t->Receive(f, end, rx);
    if (r != ReceiveStatus::kFrame) break;
    const DecodedFrame d = codec.Decode(f);
    if (d.kind == FrameKind::kHeartbeat && d.node == io.rig_node) {
      ++w.heard;
      w.state = d.state;
      times.push_back(rx);
    } else if (d.kind == FrameKind::kEmcy && d.emcy.code != 0) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "EMCY 0x%04X (error register 0x%02X)", d.emcy.code, d.emcy.error_register);
      w.emcy = buf;
    }
  }
  t->Close();
  std::vector<double> gaps;
  for (std::size_t i = 1; i < times.size(); ++i) gaps.push_back(static_cast<double>(times[i] - times[i - 1]) * 1e-9);
  if (!gaps.empty()) {
    std::nth_element(gaps.begin(), gaps.begin() + static_cast<long>(gaps.size() / 2), gaps.end());
    w.period_s = gaps[gaps.size() / 2];
  }
  return w;
}

CheckBench::CheckBench(const std::string& spec, const RigConfigFile& rig, const SupervisorConfig& supervisor,
                       ClockMode clock, const std::atomic<bool>* stop_request)
    : ts_(rig.plant.ts),
      clock_(clock),
      stop_request_(stop_request),
      supervisor_(supervisor, CommandLimits(rig.plant), rig.plant.ts) {
  const IoConfig io = IoConfigOf(rig.root);
  auto gate = std::make_unique<HeartbeatGate>(MakeTransport(spec, io.udp_controller, io.udp_rig),
                                              io.controller_heartbeat_id());
  gate_ = gate.get();
  const double timeout = clock == ClockMode::kRealtime ? io.reply_timeout : io.lockstep_reply_timeout;
  plant_ = std::make_unique<CanProtocolPlant>(std::move(gate), io, ts_, timeout);
  trace_.reserve(1 << 16);
}

CheckBench::~CheckBench() { SafeStop(); }

void CheckBench::Start() {
  supervisor_.Reset();
  plant_->Start();
  started_ = true;
  next_ns_ = MonotonicNs();
}

std::string CheckBench::stop_message() const {
  if (!supervisor_.stopping() || supervisor_.reason() == StopReason::kScenarioEnd) return {};
  const std::string fault = plant_->fault();
  if (supervisor_.reason() == StopReason::kRigFault && !fault.empty()) return fault;
  return std::string(ToString(supervisor_.reason())) + (supervisor_.detail()[0] ? ": " : "") + supervisor_.detail();
}

void CheckBench::MuteHeartbeat(bool muted) { gate_->set_muted(muted); }

void CheckBench::SetPaced(bool paced) {
  if (paced && !paced_) next_ns_ = MonotonicNs();
  paced_ = paced;
}

void CheckBench::Pace() {
  if (clock_ != ClockMode::kRealtime && !paced_) return;
  next_ns_ += static_cast<std::int64_t>(ts_ * 1e9);
  const std::int64_t now = MonotonicNs();
  if (next_ns_ < now - static_cast<std::int64_t>(ts_ * 1e9)) next_ns_ = now;  // far behind: no catching up
  std::this_thread::sleep_until(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(next_ns_)));
}

bool CheckBench::Tick(const RigCommand& cmd) {
  Pace();
  const PlantSample s = plant_->Read(k_);
  CheckSample c;
  c.t = static_cast<double>(k_) * ts_;
  c.fresh = supervisor_.AcceptSample(s);
  if (s.status == SampleStatus::kFresh) {
    if (have_raw_) {
      pos1_ += static_cast<std::int16_t>(static_cast<std::uint16_t>(s.m.pos1) - static_cast<std::uint16_t>(raw1_));
      pos2_ += static_cast<std::int16_t>(static_cast<std::uint16_t>(s.m.pos2) - static_cast<std::uint16_t>(raw2_));
    }
    raw1_ = s.m.pos1;
    raw2_ = s.m.pos2;
    have_raw_ = true;
    c.status = s.rig_status;
    c.rtt_us = static_cast<double>(s.receive_ns - plant_->last_sync_ns()) * 1e-3;
  }
  if (c.fresh) c.y = s.m.speed;
  c.pos1 = pos1_;
  c.pos2 = pos2_;
  trace_.push_back(c);
  if (stop_request_ && stop_request_->load()) supervisor_.RequestStop(StopReason::kSignal, "%s", "interrupted");
  if (const std::string f = plant_->fault(); !f.empty())
    supervisor_.RequestStop(StopReason::kRigFault, "%s", f.c_str());

  RigCommand out = cmd;
  if (supervisor_.stopping()) {
    out = supervisor_.StopCommand(last_);
  } else {
    ControlOutput limited;
    limited.u[0] = cmd.u1;
    limited.u[1] = cmd.u2;
    supervisor_.LimitCommand(limited);
    out.u1 = limited.u[0];
    out.u2 = limited.u[1];
  }
  plant_->Write(k_, out);
  last_ = out;
  ++k_;
  return !supervisor_.stopping();
}

bool CheckBench::Hold(const RigCommand& cmd, double seconds) {
  const long n = std::max(1L, std::lround(seconds / ts_));
  for (long i = 0; i < n; ++i)
    if (!Tick(cmd)) return false;
  return true;
}

bool CheckBench::Rest(double rest_speed, double timeout) {
  const long window = std::lround(0.3 / ts_);
  const long n = std::lround(timeout / ts_);
  const RigCommand zero{0.0, 0.0, 0.0, true};
  for (long i = 0; i < n; ++i) {
    if (!Tick(zero)) return false;
    if (static_cast<long>(trace_.size()) < window) continue;
    const auto first = trace_.end() - window;
    const bool slow = std::all_of(first, trace_.end(), [&](const CheckSample& c) {
      return c.fresh && std::abs(c.y) < rest_speed;
    });
    const bool counters_still =
        std::abs(trace_.back().pos1 - first->pos1) <= 4 && std::abs(trace_.back().pos2 - first->pos2) <= 4;
    if (slow && counters_still) return true;
  }
  return false;
}

void CheckBench::SafeStop() {
  if (stopped_ || !started_) return;
  stopped_ = true;
  if (!supervisor_.stopping()) supervisor_.RequestStop(StopReason::kScenarioEnd);
  for (int i = 0; i < 1000 && supervisor_.state() != SupervisorState::kStopped; ++i) Tick(last_);
  plant_->Stop();
}

}  // namespace rigmpc::app
