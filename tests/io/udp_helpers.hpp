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
#include <array>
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

/// `n` UDP ports on 127.0.0.1 that were free a moment ago, all bound at once so that they differ
/// (one port twice would be a rig node whose peer address is its own); 0 where a socket failed.
template <std::size_t n>
std::array<std::uint16_t, n> FreeUdpPorts() {
  std::array<int, n> fds{};
  std::array<std::uint16_t, n> ports{};
  for (std::size_t i = 0; i < n; ++i) {
    fds[i] = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof(a);
    if (fds[i] >= 0 && bind(fds[i], reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 &&
        getsockname(fds[i], reinterpret_cast<sockaddr*>(&a), &len) == 0)
      ports[i] = ntohs(a.sin_port);
  }
  for (int fd : fds)
    if (fd >= 0) close(fd);
  return ports;
}

inline std::uint16_t FreeUdpPort() { return FreeUdpPorts<1>()[0]; }

inline UdpEndpoint Loopback(std::uint16_t port) { return UdpEndpoint{"127.0.0.1", port}; }

/// Controller and rig ports for one test.
struct Ports {
  std::array<std::uint16_t, 2> free{FreeUdpPorts<2>()};
  std::uint16_t controller{free[0]};
  std::uint16_t rig{free[1]};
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

/// `rigmpc emulate` as a child process. Its start and exit lines go to `stderr_path`, or to a file of
/// its own in the temporary directory; `WaitUntilListening` returns once the node has bound its socket.
class EmulatorProcess {
 public:
  explicit EmulatorProcess(const std::vector<std::string>& extra_args, const std::string& stderr_path = "")
      : stderr_path_(stderr_path.empty() ? OwnStderrPath() : stderr_path), owns_stderr_(stderr_path.empty()) {
    std::vector<std::string> args = {RigmpcBinary(), "emulate"};
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 2, stderr_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    // Not the test's stdout: a child that outlives a crashed test would hold CTest's pipe open.
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  EmulatorProcess(EmulatorProcess&& o) noexcept
      : stderr_path_(std::move(o.stderr_path_)), owns_stderr_(o.owns_stderr_), pid_(o.pid_) {
    o.pid_ = -1;
    o.owns_stderr_ = false;
  }
  EmulatorProcess(const EmulatorProcess&) = delete;
  EmulatorProcess& operator=(const EmulatorProcess&) = delete;
  EmulatorProcess& operator=(EmulatorProcess&&) = delete;
  ~EmulatorProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (owns_stderr_) std::filesystem::remove(stderr_path_);
  }
  bool running() const { return pid_ > 0; }
  /// Waits until the start line (printed once the node listens) is there. A start on a loaded
  /// machine can take seconds; a process that exits first fails at once.
  bool WaitUntilListening(std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
    const auto give_up = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < give_up) {
      if (StartLineIn(stderr_path_)) return true;
      if (pid_ <= 0 || waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        return false;
      }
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
  static bool StartLineIn(const std::string& path) {
    std::ifstream in(path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return text.find("rig node") != std::string::npos;
  }
  static std::string OwnStderrPath() {
    static std::atomic<int> serial{0};
    return (std::filesystem::temp_directory_path() /
            ("rigmpc_emulate_" + std::to_string(getpid()) + "_" + std::to_string(serial++) + ".err"))
        .string();
  }

  std::string stderr_path_;
  bool owns_stderr_;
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
