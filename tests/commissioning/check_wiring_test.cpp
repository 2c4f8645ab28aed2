// `rigmpc check` against rigs wired wrong: a motor reversed, the tachometer reversed or silent, a
// dead motor. Each must fail at the first pulse that shows it, say what it saw, exit 1, and move
// nothing after it: the rig node (here on a thread, wired through io/wiring.hpp as `rigmpc emulate
// --wiring` wires it) records every command it receives.
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <thread>

#include "rigmpc/io/wiring.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/emulator_config.hpp"
#include "rigmpc_process.hpp"

namespace rigmpc::test {
namespace {

using namespace std::chrono_literals;

// Records the commands that reach the rig from the bus (before its wiring), for "no further motion".
class RecordingTransport final : public FrameTransport {
 public:
  RecordingTransport(std::unique_ptr<FrameTransport> inner, const IoConfig& io)
      : inner_(std::move(inner)), codec_(io) {}
  void Open(std::span<const std::uint32_t> ids) override { inner_->Open(ids); }
  bool Send(const CanFrame& f) noexcept override { return inner_->Send(f); }
  ReceiveStatus Receive(CanFrame& f, std::int64_t deadline_ns, std::int64_t& rx_ns) noexcept override {
    const ReceiveStatus r = inner_->Receive(f, deadline_ns, rx_ns);
    if (r == ReceiveStatus::kFrame) {
      const DecodedFrame d = codec_.Decode(f);
      if (d.kind == FrameKind::kCommands) commands.push_back(d.commands.cmd);
    }
    return r;
  }
  void Close() noexcept override { inner_->Close(); }
  bool is_open() const noexcept override { return inner_->is_open(); }
  const std::string& name() const noexcept override { return inner_->name(); }
  std::vector<RigCommand> commands;  // read after the node thread has stopped

 private:
  std::unique_ptr<FrameTransport> inner_;
  FrameCodec codec_;
};

// How many separate pulses (runs of commands with a motor beyond 0.5 V) the node received.
int Pulses(const std::vector<RigCommand>& commands) {
  int pulses = 0;
  bool in = false;
  for (const RigCommand& c : commands) {
    const bool moving = c.enable && (std::abs(c.u1) > 0.5 || std::abs(c.u2) > 0.5);
    pulses += moving && !in;
    in = moving;
  }
  return pulses;
}

struct WiringCase {
  const char* file;              // config/plants/wiring/FILE.yaml
  const char* failing_row;       // the row that must fail
  const char* says;              // what it must say
  int pulses;                    // pulses sent up to and including the failing one
};

void PrintTo(const WiringCase& c, std::ostream* os) { *os << c.file; }

class CheckWiring : public ::testing::TestWithParam<WiringCase> {};

TEST_P(CheckWiring, FailsAtTheFirstPulseThatShowsItAndMovesNothingAfter) {
  if (!std::filesystem::exists(RigmpcBinary())) GTEST_SKIP() << "no " << RigmpcBinary();
  const WiringCase& c = GetParam();
  const IoConfig io = IoConfigOf(LoadRigConfig(kSource + "/config/rig.yaml").root);
  const Wiring wiring = LoadWiring(kSource + "/config/plants/wiring/" + c.file + ".yaml");
  ASSERT_FALSE(wiring.normal());
  RigEmulator emu(LoadEmulatorConfig(kSource + "/config/emulator.yaml"), 0.005);
  const Ports p;
  auto recorder = std::make_unique<RecordingTransport>(
      std::make_unique<UdpTransport>(Loopback(p.rig), Loopback(p.controller)), io);
  RecordingTransport* record = recorder.get();
  RigNode node(emu, std::make_unique<WiredTransport>(std::move(recorder), wiring, io), io, RigNodeOptions{});
  node.Open();
  std::atomic<bool> stop{false};
  std::thread serve([&] { node.Run(stop); });

  const ProcessResult r = RunRigmpc({"check", "--plant", p.controller_spec(), "--clock", "lockstep", "--config",
                                     kSource + "/config/rig.yaml"});
  std::this_thread::sleep_for(50ms);  // the last frames (zero, disabled, NMT stop) on their way
  stop = true;
  serve.join();
  node.Close();

  EXPECT_EQ(r.status, 1) << r.output;
  const std::string row = std::string("  ") + c.failing_row;
  const std::size_t at = r.output.find(row);
  ASSERT_NE(at, std::string::npos) << r.output;
  const std::string line = r.output.substr(at, r.output.find('\n', at) - at);
  EXPECT_NE(line.find("FAIL"), std::string::npos) << line;
  EXPECT_NE(line.find(c.says), std::string::npos) << line;
  // Every row after it did not run.
  EXPECT_NE(r.output.find("drives stop on a missed heartbeat  -     not run"), std::string::npos) << r.output;
  // No further motion: the controller sent the pulses up to the failing one, then zero and disabled.
  EXPECT_EQ(Pulses(record->commands), c.pulses);
  ASSERT_FALSE(record->commands.empty());
  EXPECT_FALSE(record->commands.back().enable);
  EXPECT_EQ(node.state(), NmtState::kStopped);
  std::printf("%s: %s\n", c.file, line.c_str());
}

INSTANTIATE_TEST_SUITE_P(
    Faults, CheckWiring,
    ::testing::Values(WiringCase{"motor1_reversed", "motor 1 +", "motor 1 turns the shaft against its command", 1},
                      WiringCase{"motor2_reversed", "motor 2 +", "motor 2 turns the shaft against its command", 3},
                      WiringCase{"tachometer_reversed", "motor 1 +", "tachometer reversed", 1},
                      WiringCase{"tachometer_open", "motor 1 +", "no tachometer signal", 1},
                      WiringCase{"motor1_dead", "motor 1 +", "no motion: motor 1 dead", 1}),
    [](const ::testing::TestParamInfo<WiringCase>& i) { return std::string(i.param.file); });

// The same through `rigmpc emulate --wiring`, the way a user reproduces a fault.
TEST(CheckWiringProcess, EmulateWithAReversedMotorFailsTheCheck) {
  if (!std::filesystem::exists(RigmpcBinary())) GTEST_SKIP() << "no " << RigmpcBinary();
  const Ports p;
  EmulatorProcess emu({"--plant", p.rig_spec(), "--clock", "lockstep", "--wiring",
                       kSource + "/config/plants/wiring/motor1_reversed.yaml", "--config",
                       kSource + "/config/emulator.yaml", "--rig-config", kSource + "/config/rig.yaml", "--idle-exit",
                       "10"});
  ASSERT_TRUE(emu.WaitUntilListening()) << "rigmpc emulate did not start";
  const ProcessResult r = RunRigmpc({"check", "--plant", p.controller_spec(), "--clock", "lockstep", "--config",
                                     kSource + "/config/rig.yaml"});
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("its polarity is reversed"), std::string::npos) << r.output;
}

TEST(WiringFile, UnknownWiresAndValuesAreErrorsNamingTheKey) {
  try {
    ParseWiring(YamlNode::LoadString("motor1: backwards\n", "w.yaml"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("w.yaml:1:9: motor1: must be normal, reversed or open, got 'backwards'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseWiring(YamlNode::LoadString("brake: reversed\n", "w.yaml")), ConfigError);
  EXPECT_THROW(ParseWiring(YamlNode::LoadString("motor3: open\n", "w.yaml")), ConfigError);
  const Wiring w = ParseWiring(YamlNode::LoadString("motor2: open\ntachometer: reversed\n", "w.yaml"));
  EXPECT_EQ(w.Describe(), "motor2 open, tachometer reversed");
  RigCommand cmd{1.5, 1.5, 0.3, true};
  ApplyWiring(w, cmd);
  EXPECT_EQ(cmd.u1, 1.5);
  EXPECT_EQ(cmd.u2, 0.0);
  EXPECT_EQ(cmd.brake, 0.3);
}

}  // namespace
}  // namespace rigmpc::test
