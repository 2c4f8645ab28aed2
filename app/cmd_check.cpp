// rigmpc check: bring-up of a rig never seen before, over UDP or SocketCAN. The link first (the rig
// node's heartbeat, NMT start, a sensor frame after every SYNC), then, within small limits and with
// the supervisor armed, a short pulse per motor and direction (the tachometer's sign against the
// command's, both position counters against the speed), the brake, and the drives stopping on
// disable and on a missed heartbeat. A pass/fail table; on the first failure the shaft is stopped,
// nothing else moves and the exit status is 1.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <span>

#include "check_bench.hpp"
#include "check_verdicts.hpp"
#include "command.hpp"
#include "config_search.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"
#include "rigmpc/io/io_config.hpp"
#include "rigmpc/model/rig_config.hpp"

namespace rigmpc::app {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnCheckSignal(int) { g_stop.store(true); }

struct CheckOptions {
  std::string plant;
  std::string config;           // found by config_search.hpp when empty
  std::string clock = "realtime";
  double pulse = 2.0;           // |u| of each pulse [V]: past the stiction
  double pulse_time = 0.25;     // [s]
  double speed_limit = 5.0;     // the supervisor's overspeed during the check [V]
  double brake = 0.5;           // brake command of the brake check [V]
  double rest_timeout = 15.0;   // zero commands this long at most until the shaft is still [s]
};

void PrintTable(const std::vector<Row>& rows, std::ostream& out) {
  for (const Row& r : rows) {
    const char* v = r.verdict == Verdict::kPass ? "PASS" : (r.verdict == Verdict::kFail ? "FAIL" : "-");
    char head[64];
    std::snprintf(head, sizeof head, "  %-34s %-5s ", r.check.c_str(), v);
    out << head << (r.verdict == Verdict::kNotRun && r.seen.empty() ? "not run" : r.seen) << "\n";
  }
}

// The link: the rig's heartbeat before the start, NMT start, then 1 s of SYNCs at zero command.
bool CheckLink(CheckBench& bench, const CheckOptions& opt, const IoConfig& io, std::vector<Row>& rows) {
  const HeartbeatWatch hb = WatchHeartbeat(opt.plant, io, 3.5 * io.heartbeat_period);
  Row& beat = rows[0];
  beat.seen = Fmt("%.0f heard from node ", hb.heard) + NodeId(io.rig_node);
  if (hb.heard > 0) beat.seen += std::string(", ") + ToString(hb.state);
  if (std::isfinite(hb.period_s)) beat.seen += Fmt(", every %.0f ms", hb.period_s * 1e3);
  if (!hb.emcy.empty()) beat.seen += ", " + hb.emcy;
  const bool period_ok = std::isfinite(hb.period_s) && std::abs(hb.period_s / io.heartbeat_period - 1.0) < 0.3;
  beat.verdict = hb.heard >= 2 && period_ok && hb.emcy.empty() ? Verdict::kPass : Verdict::kFail;
  if (hb.heard == 0) beat.seen += ": no heartbeat (is the rig powered and on this bus or address?)";
  if (beat.verdict == Verdict::kFail) return false;

  Row& nmt = rows[1];
  const std::int64_t t0 = MonotonicNs();
  try {
    bench.Start();
  } catch (const std::runtime_error& e) {
    nmt.verdict = Verdict::kFail;
    nmt.seen = e.what();
    return false;
  }
  nmt.verdict = Verdict::kPass;
  nmt.seen = Fmt("operational after %.1f ms", static_cast<double>(MonotonicNs() - t0) * 1e-6);

  const std::size_t from = bench.trace().size();
  const bool ok = bench.Hold(RigCommand{0.0, 0.0, 0.0, true}, 1.0);
  const std::span<const CheckSample> s(bench.trace().begin() + static_cast<long>(from), bench.trace().end());
  long fresh = 0, flagged = 0;
  std::vector<double> rtt;
  for (std::size_t i = 0; i < s.size(); ++i) {
    fresh += s[i].fresh;
    if (std::isfinite(s[i].rtt_us)) rtt.push_back(s[i].rtt_us);
    if (i >= 2 && (s[i].status & kRigStatusWatchdog)) ++flagged;
  }
  std::sort(rtt.begin(), rtt.end());
  const CanPlantStats& st = bench.plant().stats();
  Row& sensors = rows[2];
  sensors.seen = Fmt("%.0f of %.0f SYNC answered", static_cast<double>(fresh), static_cast<double>(s.size())) +
                 (rtt.empty() ? std::string()
                              : Fmt(", round trip median %.0f us, max %.0f us", rtt[rtt.size() / 2], rtt.back())) +
                 Fmt(", %.0f stale echoes, %.0f frames rejected", static_cast<double>(st.stale_replies),
                     static_cast<double>(bench.plant().codec_stats().rejected()));
  sensors.verdict = ok && fresh >= static_cast<long>(s.size()) - 1 && flagged == 0 ? Verdict::kPass : Verdict::kFail;
  if (!ok) sensors.seen += ": " + bench.stop_message();
  if (flagged) sensors.seen += ": the rig reports its watchdog tripped";
  return sensors.verdict == Verdict::kPass;
}

bool RestRow(CheckBench& bench, const CheckOptions& opt, Row& row) {
  if (bench.Rest(0.05, opt.rest_timeout)) return true;
  row.verdict = Verdict::kFail;
  row.seen = bench.stopping() ? bench.stop_message()
                              : Fmt("the shaft is not still after %.0f s of zero commands", opt.rest_timeout);
  return false;
}

std::span<const CheckSample> Since(const CheckBench& bench, std::size_t from) {
  return {bench.trace().begin() + static_cast<long>(from), bench.trace().end()};
}

bool CheckPulse(CheckBench& bench, const CheckOptions& opt, const PositionFusionConfig& pos, int motor, int direction,
                Row& row) {
  if (!RestRow(bench, opt, row)) return false;
  const std::size_t from = bench.trace().size();
  const double u = direction * opt.pulse;
  bool ok = bench.Hold(RigCommand{motor == 1 ? u : 0.0, motor == 2 ? u : 0.0, 0.0, true}, opt.pulse_time);
  ok = ok && bench.Hold(RigCommand{0.0, 0.0, 0.0, true}, 0.3);
  const std::string name = row.check;
  row = JudgePulse(name, motor, direction, opt.pulse, opt.pulse_time, MotionOf(Since(bench, from), bench.ts()), pos);
  if (!ok) {
    row.verdict = Verdict::kFail;
    row.seen += ": safe stop: " + bench.stop_message();
  }
  return row.verdict == Verdict::kPass;
}

// Spin up with motor 1, then compare the free coast with the braked one.
bool CheckBrake(CheckBench& bench, const CheckOptions& opt, Row& row) {
  if (!RestRow(bench, opt, row)) return false;
  bool ok = bench.Hold(RigCommand{opt.pulse, 0.0, 0.0, true}, opt.pulse_time);
  const std::size_t free_from = bench.trace().size();
  ok = ok && bench.Hold(RigCommand{0.0, 0.0, 0.0, true}, 0.2);
  const double free = Slope(Since(bench, free_from));
  const std::size_t brake_from = bench.trace().size();
  ok = ok && bench.Hold(RigCommand{0.0, 0.0, opt.brake, true}, 0.2);
  const double braked = Slope(Since(bench, brake_from));
  row.seen = Fmt("coasting %+.2f V/s, with brake %.2f V %+.2f V/s", free, opt.brake, braked);
  row.verdict = ok && braked < -0.5 && braked < 2.0 * free ? Verdict::kPass : Verdict::kFail;
  if (!ok) row.seen += ": safe stop: " + bench.stop_message();
  else if (row.verdict == Verdict::kFail) row.seen += ": the brake does not slow the shaft (brake channel?)";
  return row.verdict == Verdict::kPass;
}

// Spin up with motor 1 and hold it driving; then `cut` (disable, or mute the heartbeat) and see the
// drives let go: the rig's status bit and the shaft coasting down.
template <class Cut>
bool CheckDrivesStop(CheckBench& bench, const CheckOptions& opt, Row& row, std::uint8_t status_bit, double cut_time,
                     Cut cut) {
  if (!RestRow(bench, opt, row)) return false;
  const RigCommand drive{0.7 * opt.pulse, 0.0, 0.0, true};
  bool ok = bench.Hold(RigCommand{opt.pulse, 0.0, 0.0, true}, opt.pulse_time);
  const std::size_t on_from = bench.trace().size();
  ok = ok && bench.Hold(drive, 0.2);
  const double on = Slope(Since(bench, on_from));
  const std::size_t cut_from = bench.trace().size();
  ok = ok && cut(drive, cut_time);
  const std::span<const CheckSample> after = Since(bench, cut_from);
  std::size_t first = after.size();
  for (std::size_t i = 0; i < after.size() && first == after.size(); ++i)
    if (after[i].status & status_bit) first = i;
  const double off = first + 8 < after.size() ? Slope(after.subspan(first)) : NAN;
  row.seen = Fmt("driving %+.2f V/s; ", on) +
             (first < after.size() ? Fmt("the rig reports it after %.0f ms, then %+.2f V/s",
                                         static_cast<double>(first) * bench.ts() * 1e3, off)
                                   : std::string("the rig never reports it"));
  row.verdict = ok && first < after.size() && off < -0.3 && off < on - 0.5 ? Verdict::kPass : Verdict::kFail;
  if (!ok) row.seen += ": safe stop: " + bench.stop_message();
  else if (row.verdict == Verdict::kFail) row.seen += ": the drives do not stop";
  return row.verdict == Verdict::kPass;
}

int Run(CheckOptions opt) {
  if (opt.plant.empty() || opt.plant == "emulator")
    throw std::invalid_argument("check: --plant must be a device: udp:LOCAL,REMOTE or can:IFACE");
  ResolveConfig(opt.config);
  const RigConfigFile rig = LoadRigConfig(opt.config);
  const IoConfig io = IoConfigOf(rig.root);
  const PositionFusionConfig pos = ParseEstimatorConfig(rig.root["estimator"]).position;
  SupervisorConfig sup = ParseSupervisorConfig(rig.root["supervisor"]);
  sup.overspeed = opt.speed_limit;
  sup.tracking_error_limit = 0;  // no reference
  sup.stuck_ticks = 0;           // a still shaft may read a constant speed; the pulses judge the tachometer
  const ClockMode clock = ParseClockMode(opt.clock);

  std::vector<Row> rows;
  for (const char* check : {"rig heartbeat (before start)", "NMT start", "a sensor frame after each SYNC",
                            "motor 1 +", "motor 1 -", "motor 2 +", "motor 2 -", "brake slows the shaft",
                            "drives stop on disable", "drives stop on a missed heartbeat"})
    rows.push_back(Row{check, Verdict::kNotRun, ""});
  std::cout << "rigmpc check on " << opt.plant << ": rig node " << NodeId(io.rig_node) << ", Ts "
            << rig.plant.ts * 1e3 << " ms, " << opt.clock << " clock, pulses of " << opt.pulse << " V for "
            << opt.pulse_time << " s, speed limit " << opt.speed_limit << " V\n";
  g_stop = false;
  std::signal(SIGINT, OnCheckSignal);
  std::signal(SIGTERM, OnCheckSignal);
  bool passed = false;
  {
    CheckBench bench(opt.plant, rig, sup, clock, &g_stop);
    const auto hb_drop = [&](const RigCommand& drive, double seconds) {
      bench.SetPaced(true);  // the rig's watchdog counts wall-clock time
      bench.MuteHeartbeat(true);
      const bool ok = bench.Hold(drive, seconds);
      bench.MuteHeartbeat(false);
      bench.SetPaced(false);
      return ok;
    };
    const auto disable = [&](const RigCommand& drive, double seconds) {
      RigCommand off = drive;
      off.enable = false;
      return bench.Hold(off, seconds);
    };
    passed = CheckLink(bench, opt, io, rows) && CheckPulse(bench, opt, pos, 1, +1, rows[3]) &&
             CheckPulse(bench, opt, pos, 1, -1, rows[4]) && CheckPulse(bench, opt, pos, 2, +1, rows[5]) &&
             CheckPulse(bench, opt, pos, 2, -1, rows[6]) && CheckBrake(bench, opt, rows[7]) &&
             CheckDrivesStop(bench, opt, rows[8], kRigStatusDisabled, 0.3, disable) &&
             CheckDrivesStop(bench, opt, rows[9], kRigStatusWatchdog, io.heartbeat_timeout + 0.2, hb_drop);
    bench.SafeStop();
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  PrintTable(rows, std::cout);
  long n_pass = 0;
  for (const Row& r : rows) n_pass += r.verdict == Verdict::kPass;
  std::cout << "check: " << n_pass << " of " << rows.size() << " passed"
            << (passed ? "; the rig is wired as the config says (next: rigmpc identify)\n"
                       : "; stopped at the first failure, the drives disabled (docs/commissioning.md)\n");
  return passed ? kExitOk : kExitRuntimeFault;
}

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<CheckOptions>();
  sub.add_option("--plant", opt->plant, "the rig: udp:LOCAL,REMOTE (HOST:PORT each, loopback defaults) or can:IFACE")
      ->required();
  sub.add_option("--config", opt->config, kConfigHelp);
  sub.add_option("--clock", opt->clock, "realtime (5 ms ticks) or lockstep (with `rigmpc emulate --clock lockstep`)")
      ->check(CLI::IsMember({"realtime", "lockstep"}))
      ->capture_default_str();
  sub.add_option("--pulse", opt->pulse, "|command| of each motor pulse [V]")
      ->check(CLI::Range(0.5, 2.5))
      ->capture_default_str();
  sub.add_option("--pulse-time", opt->pulse_time, "length of each pulse [s]")
      ->check(CLI::Range(0.05, 1.0))
      ->capture_default_str();
  sub.add_option("--speed-limit", opt->speed_limit, "|speed| that stops the check (the supervisor's overspeed) [V]")
      ->check(CLI::Range(1.0, 7.5))
      ->capture_default_str();
  sub.add_option("--brake", opt->brake, "brake command of the brake check [V]")
      ->check(CLI::Range(0.1, 2.0))
      ->capture_default_str();
  sub.footer(
      "Example: rigmpc check --plant can:can0\n"
      "         rigmpc emulate --plant udp --clock lockstep &  rigmpc check --plant udp --clock lockstep\n"
      "Checks, in order, stopping at the first failure with the drives disabled (exit 1): the rig node's\n"
      "heartbeat, NMT start, a sensor frame after each SYNC (1 s at rest), a pulse per motor and direction\n"
      "(the tachometer's sign and both position counters against the command, a wrong polarity or a silent\n"
      "sensor fails), the brake slowing the shaft, the drives stopping when disabled and when the\n"
      "controller's heartbeat stops. About 30 s on a rig (the shaft coasts to rest between the pulses).");
  return [opt] { return Run(*opt); };
}

const Registration kRegistration{"check", "Bring-up checks of a rig: link, polarities, sensors, brake, stops",
                                 &SetUp};

}  // namespace
}  // namespace rigmpc::app
