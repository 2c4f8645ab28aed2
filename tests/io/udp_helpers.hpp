#pragma once
// Helpers for the loopback tests: free ports, a rig node on its own thread, a `rigmpc emulate`
// child process, and a small proportional controller.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "rigmpc/control/controller.hpp"
#include "rigmpc/io/rig_node.hpp"
#include "rigmpc/io/transport.hpp"

extern char** environ;

namespace rigmpc::test {

/// A UDP port on 127.0.0.1 that was free a moment ago.
inline std::uint16_t FreeUdpPort() {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

inline UdpEndpoint Loopback(std::uint16_t port) { return UdpEndpoint{"127.0.0.1", port}; }

/// Controller and rig ports for one test.
struct Ports {
  std::uint16_t controller{FreeUdpPort()};
  std::uint16_t rig{FreeUdpPort()};
  std::string controller_spec() const {
    return "udp:127.0.0.1:" + std::to_string(controller) + ",127.0.0.1:" + std::to_string(rig);
  }
  std::string rig_spec() const {
    return "udp:127.0.0.1:" + std::to_string(rig) + ",127.0.0.1:" + std::to_string(controller);
  }
};

/// A RigNode served on its own thread until Kill() or destruction.
class NodeThread {
 public:
  NodeThread(RigEmulator& emu, const Ports& p, const IoConfig& io, RigNodeOptions opt = {})
      : node_(emu, std::make_unique<UdpTransport>(Loopback(p.rig), Loopback(p.controller)), io, opt) {
    node_.Open();
    thread_ = std::thread([this] { node_.Run(stop_); });
  }
  ~NodeThread() { Kill(); }
  /// The node vanishes: no more frames, no NMT, no goodbye.
  void Kill() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    node_.Close();
  }
  RigNode& node() { return node_; }

 private:
  RigNode node_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

inline std::string RigmpcBinary() { return std::string(RIGMPC_BINARY_DIR) + "/app/rigmpc"; }

/// `rigmpc emulate` as a child process; with `stderr_path` its start and exit lines go there
/// (otherwise --quiet).
class EmulatorProcess {
 public:
  explicit EmulatorProcess(const std::vector<std::string>& extra_args, const std::string& stderr_path = "") {
    std::vector<std::string> args = {RigmpcBinary(), "emulate"};
    if (stderr_path.empty()) args.push_back("--quiet");
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    if (!stderr_path.empty())
      posix_spawn_file_actions_addopen(&actions, 2, stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~EmulatorProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool running() const { return pid_ > 0; }
  /// With a stderr_path: waits until the start line (printed once the node listens) is there.
  static bool WaitForStart(const std::string& stderr_path, std::chrono::milliseconds timeout) {
    const auto give_up = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < give_up) {
      std::ifstream in(stderr_path);
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (text.find("rig node") != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  void Kill(int sig = SIGKILL) {
    if (pid_ > 0) kill(pid_, sig);
  }
  /// Waits for the exit and returns the exit status (or 128 + signal).
  int Wait() {
    int status = 0;
    if (pid_ <= 0) return -1;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  pid_t pid_{-1};
};

/// Enough of a controller to move the shaft: feed-forward past the dead zone plus a P term.
class TestController final : public Controller {
 public:
  std::string_view name() const noexcept override { return "test-p"; }
  bool uses_friction_model() const noexcept override { return true; }
  void Reset(double) noexcept override {}
  ControlOutput Compute(const ControlInput& in) noexcept override {
    ControlOutput out;
    const double e = in.r - in.y_hat;
    const double ff = in.r > 0.05 ? 1.05 + in.r / 25.0 : (in.r < -0.05 ? -1.05 + in.r / 25.0 : 0.0);
    out.u[0] = std::clamp(ff + 0.8 * e, -2.5, 2.5);
    out.u[1] = std::clamp(0.3 * e, -2.5, 2.5);
    return out;
  }
};

}  // namespace rigmpc::test
