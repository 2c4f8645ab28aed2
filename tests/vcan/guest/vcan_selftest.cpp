// The vcan test's guest program (tests/vcan/run_vcan_test.sh boots it under qemu): the controller's
// CAN plant against the emulator's rig node over SocketCAN on a vcan interface, both in this process
// on separate sockets, as on a bus. Statically linked; prints one line per check and exits 0 when all
// pass.
#include <linux/can.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "rigmpc/io/can_plant.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "rigmpc/io/rig_node.hpp"
#include "rigmpc/io/transport.hpp"
#include "rigmpc/model/emulator_config.hpp"

namespace {

using namespace rigmpc;
int g_failures = 0;

void Check(bool ok, const std::string& what) {
  std::printf("RIGMPC-VCAN: %s %s\n", ok ? "ok  " : "FAIL", what.c_str());
  std::fflush(stdout);
  if (!ok) ++g_failures;
}

class Node {
 public:
  Node(RigEmulator& emu, const std::string& iface, RigNodeOptions opt = {})
      : node_(emu, std::make_unique<SocketCanTransport>(iface), IoConfig{}, opt) {
    node_.Open();
    thread_ = std::thread([this] { node_.Run(stop_); });
  }
  ~Node() { Kill(); }
  void Kill() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    node_.Close();
  }
  RigNode& node() { return node_; }

 private:
  RigNode node_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

std::unique_ptr<CanProtocolPlant> Controller(const std::string& iface, double timeout) {
  return std::make_unique<CanProtocolPlant>(std::make_unique<SocketCanTransport>(iface), IoConfig{}, 0.005, timeout);
}

// Lockstep: the same samples as the in-process emulator, tick by tick; the RTT over vcan.
void LockstepMatchesInProcess(const std::string& iface) {
  const EmulatorConfig ec = DefaultEmulatorConfig();
  RigEmulator local(ec, 0.005), remote(ec, 0.005);
  EmulatorPlant reference(local);
  Node node(remote, iface);
  // 2 s per reply: qemu's software CPU on a loaded host can stall the guest for half a second.
  auto plant = Controller(iface, 2.0);
  plant->Start();
  Check(plant->rig_state() == NmtState::kOperational, "NMT start: the rig node reports operational");
  bool same = true;
  long fresh = 0;
  std::vector<double> rtt;
  for (long k = 0; k < 400; ++k) {
    const RigCommand cmd{k < 200 ? 2.0 : -1.5, k < 100 ? 0.0 : 1.25, k > 300 ? 0.25 : 0.0, true};
    const PlantSample a = reference.Read(k);
    const PlantSample b = plant->Read(k);
    if (b.status == SampleStatus::kFresh) {
      ++fresh;
      rtt.push_back(static_cast<double>(b.receive_ns - plant->last_sync_ns()) * 1e-3);
    }
    if (b.status != SampleStatus::kFresh || std::abs(a.m.speed - b.m.speed) > 1e-9 || a.m.pos1 != b.m.pos1 ||
        a.m.pos2 != b.m.pos2) {
      if (same) std::printf("RIGMPC-VCAN: first difference at tick %ld: %g vs %g\n", k, a.m.speed, b.m.speed);
      same = false;
    }
    reference.Write(k, cmd);
    plant->Write(k, cmd);
  }
  plant->Stop();
  Check(fresh == 400, "400 SYNC answered by 400 TPDO1 (" + std::to_string(fresh) + ")");
  Check(same, "lockstep over vcan0: the same samples as the in-process emulator (same seed)");
  Check(plant->codec_stats().rejected() == 0, "no frame rejected");
  std::sort(rtt.begin(), rtt.end());
  if (!rtt.empty())
    std::printf("RIGMPC-VCAN: round trip SYNC -> TPDO1 under qemu: median %.0f us, p99 %.0f us\n", rtt[rtt.size() / 2],
                rtt[rtt.size() * 99 / 100]);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  Check(node.node().state() == NmtState::kStopped, "Stop(): NMT stop puts the rig node in stopped");
  Check(!node.node().held_command().enable, "Stop(): the last command is zero and disabled");
}

// Kernel filters: the controller's socket never sees ids it did not ask for; the kernel stamps frames.
void FiltersAndTimestamps(const std::string& iface) {
  SocketCanTransport controller(iface), other(iface);
  const std::uint32_t ids[] = {0x190, 0x710, 0x090};
  controller.Open(ids);
  other.Open({});
  CanFrame f;
  f.id = 0x123;
  f.len = 2;
  other.Send(f);
  f.id = 0x190;
  f.len = 8;
  f.data = {0x29, 0x09, 0, 0, 0, 0, 0, 1};
  const std::int64_t sent = MonotonicNs();
  other.Send(f);
  CanFrame got;
  std::int64_t rx = 0;
  const ReceiveStatus r = controller.Receive(got, MonotonicNs() + 1'000'000'000, rx);
  Check(r == ReceiveStatus::kFrame && got.id == 0x190U, "kernel filter: 0x123 dropped, 0x190 delivered");
  Check(rx >= sent - 1'000'000 && rx <= MonotonicNs(), "SO_TIMESTAMP receive time on CLOCK_MONOTONIC");
  Check(controller.Receive(got, MonotonicNs() + 50'000'000, rx) == ReceiveStatus::kTimeout, "nothing else arrived");
}

// EMCY from the rig is a fault of the plant; a bus-off error frame is noticed.
void EmcyAndErrors(const std::string& iface) {
  RigEmulator remote(DefaultEmulatorConfig(), 0.005);
  Node node(remote, iface);
  auto plant = Controller(iface, 0.5);
  plant->Start();
  plant->Read(0);
  plant->Write(0, RigCommand{});
  node.node().SendEmcy(EmcyPayload{0x3210, 0x81, {}});
  for (long k = 1; k < 5; ++k) {
    plant->Read(k);
    plant->Write(k, RigCommand{});
  }
  Check(plant->fault().find("EMCY 0x3210") != std::string::npos, "EMCY decoded into Plant::fault(): " + plant->fault());
  // A bus-off error frame as a CAN controller would report it (vcan passes what a socket sends).
  SocketCanTransport injector(iface);
  injector.Open({});
  CanFrame err;
  err.id = kCanErrFlag | kCanErrBusOff;
  err.len = 8;
  const bool sent = injector.Send(err);
  for (long k = 5; k < 8; ++k) plant->Read(k);
  if (sent)
    Check(plant->stats().error_frames >= 1 && plant->bus_off(), "bus-off error frame received and handled");
  else
    std::printf("RIGMPC-VCAN: note: this kernel refuses to send error frames on vcan; bus-off not exercised\n");
  plant->Stop();
}

// The controller disappears: the rig node zeroes the motors 300 ms after its last heartbeat/command.
void ControllerGone(const std::string& iface) {
  RigEmulator remote(DefaultEmulatorConfig(), 0.005);
  Node node(remote, iface, RigNodeOptions{false, 0.0, true});
  auto plant = Controller(iface, 0.01);
  plant->Start();
  for (long k = 0; k < 60; ++k) {
    plant->Read(k);
    plant->Write(k, RigCommand{2.0, 1.0, 0.0, true});
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  Check(!node.node().watchdog_active() && remote.speed() > 0.0, "the rig runs while the controller is there");
  const std::int64_t gone = MonotonicNs();
  plant->transport().Close();
  while (!node.node().watchdog_active() && MonotonicNs() - gone < 3'000'000'000)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const double ms = static_cast<double>(node.node().watchdog_trip_ns() - node.node().last_controller_ns()) * 1e-6;
  char buf[128];
  std::snprintf(buf, sizeof(buf), "controller gone: motors zeroed %.1f ms after its last frame", ms);
  Check(node.node().watchdog_active() && ms >= 300.0 && ms <= 340.0, buf);
  node.Kill();
  Check(!node.node().held_command().enable && node.node().held_command().u1 == 0.0, "the held command is zero");
}

// The rig disappears: the controller's samples go missing and the rig heartbeat times out.
void RigGone(const std::string& iface) {
  RigEmulator remote(DefaultEmulatorConfig(), 0.005);
  auto node = std::make_unique<Node>(remote, iface);
  auto plant = Controller(iface, 0.01);
  plant->Start();
  for (long k = 0; k < 20; ++k) {
    plant->Read(k);
    plant->Write(k, RigCommand{});
  }
  node->Kill();
  long missing = 0;
  for (long k = 20; k < 60; ++k) {
    if (plant->Read(k).status == SampleStatus::kMissing) ++missing;
    plant->Write(k, RigCommand{});
  }
  Check(missing == 40, "rig gone: every later sample is missing");
  Check(plant->fault().find("no heartbeat from rig node 0x10") != std::string::npos, "rig heartbeat lost: " + plant->fault());
  plant->Stop();
}

}  // namespace

int main(int argc, char** argv) {
  const std::string iface = argc > 1 ? argv[1] : "vcan0";
  std::printf("RIGMPC-VCAN: SocketCAN tests on %s\n", iface.c_str());
  try {
    FiltersAndTimestamps(iface);
    LockstepMatchesInProcess(iface);
    EmcyAndErrors(iface);
    ControllerGone(iface);
    RigGone(iface);
  } catch (const std::exception& e) {
    Check(false, std::string("exception: ") + e.what());
  }
  std::printf("RIGMPC-VCAN: %d failure(s)\n", g_failures);
  return g_failures == 0 ? 0 : 1;
}
