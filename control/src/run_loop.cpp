#include "rigmpc/control/run_loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "rigmpc/model/emulator.hpp"

namespace rigmpc {
namespace {

std::int64_t NowNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void SleepUntilNs(std::int64_t t_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// Keeps the plant stopped on every exit path, exceptions included.
struct StopGuard {
  Plant& plant;
  ~StopGuard() { plant.Stop(); }
};

}  // namespace

ClockMode ParseClockMode(const std::string& s) {
  if (s == "realtime") return ClockMode::kRealtime;
  if (s == "lockstep") return ClockMode::kLockstep;
  if (s == "fast") return ClockMode::kFast;
  throw std::invalid_argument("--clock must be realtime, lockstep or fast, got '" + s + "'");
}

std::vector<std::string> RequestRealtime(int cpu, int priority) {
  std::vector<std::string> warnings;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    warnings.push_back(std::string("mlockall refused (") + std::strerror(errno) + "): pages may fault in");
  sched_param sp{};
  sp.sched_priority = priority;
  if (const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); err != 0)
    warnings.push_back(std::string("SCHED_FIFO refused (") + std::strerror(err) +
                       "): running at normal priority");
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(cpu), &set);
    if (const int err = pthread_setaffinity_np(pthread_self(), sizeof(set), &set); err != 0)
      warnings.push_back(std::string("CPU affinity refused (") + std::strerror(err) + ")");
  }
  return warnings;
}

LoopResult RunLoop(Plant& plant, SpeedEstimator& estimator, Controller& controller, Supervisor& supervisor,
                   const Scenario& scenario, const LoopOptions& opt, RecordSink& sink) {
  const long scenario_ticks = scenario.Ticks(opt.ts);
  const auto period_ns = static_cast<std::int64_t>(std::llround(opt.ts * 1e9));
  std::vector<double> preview(static_cast<std::size_t>(std::max(controller.preview_length(), 0)));
  supervisor.Reset();

  plant.Start();
  StopGuard guard{plant};

  LoopResult result;
  RigCommand command{0.0, 0.0, 0.0, true};
  double last_valid_y = 0.0;
  bool initialized = false;
  const std::int64_t start_ns = NowNs() + period_ns;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  int signals_seen = opt.signals ? opt.signals->load(std::memory_order_relaxed) : 0;
  bool stop_request_seen = false;
  bool operator_stop_seen = false;
  const OperatorInput* op = opt.operator_input;
  long scenario_k = 0;  // the scenario's own clock: it stands still while the operator pauses it

  for (long k = 0;; ++k) {
    const bool in_scenario = scenario_k < scenario_ticks;
    if (!in_scenario && !supervisor.stopping()) break;  // the scenario ended normally
    if (supervisor.state() == SupervisorState::kStopped) break;

    TickRecord rec;
    const std::int64_t deadline = start_ns + k * period_ns;
    if (opt.clock == ClockMode::kRealtime) {
      SleepUntilNs(deadline);
      rec.late_us = static_cast<double>(NowNs() - deadline) * 1e-3;
    }
    const double t = static_cast<double>(k) * opt.ts;
    const double ts_scenario = static_cast<double>(scenario_k) * opt.ts;
    rec.t = t;
    const bool manual = op && op->manual.load(std::memory_order_relaxed);
    const double brake_now = manual ? std::clamp(op->brake.load(std::memory_order_relaxed), 0.0, op->brake_limit)
                                    : scenario.brake.Value(ts_scenario);

    // 1. read, 2. supervisor checks it
    const PlantSample sample = plant.Read(k);
    const bool valid = supervisor.AcceptSample(sample);
    if (valid) last_valid_y = sample.m.speed;
    rec.y = valid ? sample.m.speed : kNaN;
    rec.sample_status = static_cast<std::uint8_t>(sample.status);
    const int signals = opt.signals ? opt.signals->load(std::memory_order_relaxed) : 0;
    const bool requested = !stop_request_seen && opt.stop_request && opt.stop_request->load(std::memory_order_relaxed);
    if (signals != signals_seen || requested) {
      signals_seen = signals;
      stop_request_seen = stop_request_seen || requested;
      if (supervisor.stopping()) supervisor.EndStopNow();
      else supervisor.RequestStop(StopReason::kSignal);
    }
    if (op && !operator_stop_seen && op->stop.load(std::memory_order_relaxed)) {
      operator_stop_seen = true;
      if (!supervisor.stopping()) supervisor.RequestStop(StopReason::kOperator);
    }
    if (const std::string f = plant.fault(); !f.empty() && !supervisor.stopping()) {
      supervisor.RequestStop(StopReason::kRigFault);
      result.message = f;
    }

    // 3. estimator
    const auto t0 = std::chrono::steady_clock::now();
    bool gated = false;
    if (!initialized && valid) {
      estimator.Reset(sample.m.speed);
      controller.Reset(sample.m.speed);
      initialized = true;
    } else {
      // With its time, so that a sample that is not newer than the last one fused (a duplicated
      // frame, the first ticks of a growing delay) is dropped as stale rather than fused again.
      EstimatorSample es;
      es.speed = valid ? sample.m.speed : kNaN;
      es.speed_valid = valid && initialized;
      es.t = valid ? sample.m.t : kNaN;
      es.position_valid = valid;
      es.pos1 = sample.m.pos1;
      es.pos2 = sample.m.pos2;
      const EstimatorEvent ev = estimator.Update(es, command.u1, command.u2);
      // An outlier the innovation gate rejected must not reach controllers that read y (PI, LQI):
      // they see the prediction instead, as while bridging (tests/faults, SpikesAreRejectedByTheGate).
      if (ev == EstimatorEvent::kRejected) {
        last_valid_y = estimator.speed();
        gated = true;
      }
    }
    if (estimator.sensor_fault())
      supervisor.RequestStop(StopReason::kSensorFault, "the estimator rejected %d samples in a row",
                             estimator.consecutive_rejections());
    rec.y_hat = estimator.speed();
    rec.d_hat = estimator.disturbance();
    rec.delay_hat = estimator.command_delay();
    rec.shaft_fraction_hat = estimator.shaft_fraction();
    rec.friction_size_hat = estimator.friction_scale();
    rec.r = manual ? std::clamp(op->setpoint.load(std::memory_order_relaxed), -op->speed_limit, op->speed_limit)
                   : scenario.reference.Value(ts_scenario);
    if (initialized && in_scenario) {
      supervisor.CheckTracking(t, rec.r, rec.y_hat);
      supervisor.CheckStall(t, command, rec.y_hat);  // the command held over the last tick
    }

    // 4. controller, 5. supervisor limits
    if (!supervisor.stopping() && initialized) {
      if (manual) std::fill(preview.begin(), preview.end(), rec.r);
      else scenario.Preview(ts_scenario, opt.ts, preview);
      ControlInput in;
      in.k = k;
      in.t = t;
      in.y = last_valid_y;
      in.y_hat = estimator.speed();
      in.d_hat = estimator.disturbance();
      in.shaft_fraction = estimator.shaft_fraction();
      in.friction_scale = estimator.friction_scale();
      in.command_delay = estimator.command_delay();
      in.command_delay_std = estimator.unstated_delay_std();
      in.r = rec.r;
      in.preview = preview;
      in.u_prev[0] = command.u1;
      in.u_prev[1] = command.u2;
      in.measurement_valid = valid && !gated;
      ControlOutput out = controller.Compute(in);
      supervisor.LimitCommand(out);
      rec.qp_status = out.qp_status;
      rec.qp_iter = out.qp_iterations;
      rec.control_status = static_cast<std::uint8_t>(out.status);
      command = {out.u[0], out.u[1], brake_now, true};
    } else if (supervisor.stopping()) {
      command = supervisor.StopCommand(command);
      command.brake = in_scenario ? brake_now : 0.0;
    } else {
      command = {0.0, 0.0, brake_now, true};  // no valid sample yet
    }
    rec.solve_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();

    // 6. write, 7. log
    plant.Write(k, command);
    rec.u1 = command.u1;
    rec.u2 = command.u2;
    rec.brake = command.brake;
    rec.y_true = opt.truth ? opt.truth->speed() : kNaN;
    rec.supervisor_state = static_cast<std::uint8_t>(supervisor.state());
    sink.Push(rec);
    if (opt.clock == ClockMode::kRealtime && NowNs() > deadline + period_ns) ++result.deadline_misses;
    if (opt.status) opt.status->OnTick(k, rec, result.deadline_misses);
    result.ticks = k + 1;
    if (!(op && op->paused.load(std::memory_order_relaxed))) ++scenario_k;
  }
  result.reason = supervisor.stopping() ? supervisor.reason() : StopReason::kScenarioEnd;
  if (result.message.empty())
    result.message = supervisor.stopping() && supervisor.detail()[0] != '\0'
                         ? std::string(ToString(result.reason)) + ": " + supervisor.detail()
                         : ToString(result.reason);
  return result;
}

}  // namespace rigmpc
