#include "rigmpc/io/fault_plant.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace rigmpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool IsLinkFault(FaultKind k) noexcept { return k == FaultKind::kHeartbeatLoss || k == FaultKind::kBusOff; }

// The command u with its part beyond the dead zone scaled by `factor`.
double ScaleEffort(double u, double dead_zone, double factor) noexcept {
  const double excess = std::abs(u) - dead_zone;
  if (excess <= 0.0) return u;
  return std::copysign(dead_zone + factor * excess, u);
}

}  // namespace

FaultPlant::FaultPlant(Plant& inner, std::vector<Fault> faults, const FaultPlantOptions& options)
    : inner_(inner),
      faults_(std::move(faults)),
      opt_(options),
      stuck_value_(faults_.size(), kNaN),
      link_since_(faults_.size(), kNaN),
      inner_name_(inner.name()),
      rng_(options.seed) {
  if (!(opt_.ts > 0)) throw std::invalid_argument("FaultPlant: ts must be > 0");
  for (const Fault& f : faults_)
    if (f.kind == FaultKind::kDelayed && !(f.magnitude >= 1 && f.magnitude < kHistory))
      throw std::invalid_argument("FaultPlant: a delay must be 1.." + std::to_string(kHistory - 1) + " ticks");
}

PlantSample FaultPlant::Read(long k) noexcept {
  const double t = static_cast<double>(k) * opt_.ts;
  now_ = t;
  const PlantSample raw = inner_.Read(k);
  history_[static_cast<std::size_t>(k % kHistory)] = raw;
  PlantSample s = raw;
  bool altered = false;
  auto count = [this, &altered](FaultKind kind) {
    ++active_[static_cast<std::size_t>(kind)];
    altered = true;
  };

  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const Fault& f = faults_[i];
    if (!f.ActiveAt(t)) {
      if (f.kind == FaultKind::kStuck) stuck_value_[i] = kNaN;  // a later fault holds afresh
      continue;
    }
    switch (f.kind) {
      case FaultKind::kDelayed: {
        const long n = std::lround(f.magnitude);
        if (k >= n) {
          s = history_[static_cast<std::size_t>((k - n) % kHistory)];
        } else {
          s.status = SampleStatus::kMissing;
        }
        count(f.kind);
        break;
      }
      case FaultKind::kDuplicated:
        // The previous tick's frame arrives again in place of this tick's.
        if (k >= 1 && uniform_(rng_) < f.magnitude) s = history_[static_cast<std::size_t>((k - 1) % kHistory)];
        count(f.kind);
        break;
      default:
        break;
    }
  }
  // Value faults on what the sensor reports, then the faults that lose the sample.
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const Fault& f = faults_[i];
    if (!f.ActiveAt(t)) continue;
    switch (f.kind) {
      case FaultKind::kStuck:
        if (std::isnan(stuck_value_[i])) stuck_value_[i] = have_last_ ? last_returned_.m.speed : s.m.speed;
        s.m.speed = stuck_value_[i];
        count(f.kind);
        break;
      case FaultKind::kNaN:
        s.m.speed = kNaN;
        count(f.kind);
        break;
      case FaultKind::kSpike:
        s.m.speed += f.magnitude;
        count(f.kind);
        break;
      case FaultKind::kNoise:
        s.m.speed += f.magnitude * normal_(rng_);
        count(f.kind);
        break;
      default:
        break;
    }
  }
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const Fault& f = faults_[i];
    if (!f.ActiveAt(t)) continue;
    switch (f.kind) {
      case FaultKind::kLost:
        if (uniform_(rng_) < f.magnitude) s.status = SampleStatus::kMissing;
        count(f.kind);
        break;
      case FaultKind::kDropout:
      case FaultKind::kNoReply:
      case FaultKind::kBusOff:
        s.status = SampleStatus::kMissing;
        count(f.kind);
        break;
      case FaultKind::kHeartbeatLoss:
        count(f.kind);
        break;
      default:
        break;
    }
    if (IsLinkFault(f.kind)) {
      if (std::isnan(link_since_[i])) link_since_[i] = t;
      if (!declared_ && t - link_since_[i] >= f.magnitude - 1e-9) {
        declared_ = true;
        std::snprintf(message_, sizeof(message_), "%s: %s for %.3f s (injected at t = %.3f s)", inner_name_.c_str(),
                      f.kind == FaultKind::kBusOff ? "bus-off, not restarted" : "rig heartbeat missing",
                      t - link_since_[i], f.t);
      }
    }
  }
  if (s.status == SampleStatus::kMissing && raw.status != SampleStatus::kMissing) {
    s.m.speed = kNaN;  // a lost sample carries no value
  }
  if (altered) ++samples_altered_;
  last_returned_ = s;
  have_last_ = s.status != SampleStatus::kMissing;
  return s;
}

void FaultPlant::Write(long k, const RigCommand& cmd) noexcept {
  const double t = static_cast<double>(k) * opt_.ts;
  RigCommand c = cmd;
  bool altered = false;
  for (const Fault& f : faults_) {
    if (!f.ActiveAt(t)) continue;
    switch (f.kind) {
      case FaultKind::kMotorDead:
        (f.magnitude == 1.0 ? c.u1 : c.u2) = 0.0;
        break;
      case FaultKind::kBrakeOverload:
        c.brake = f.magnitude;
        break;
      case FaultKind::kGainError:
        c.u1 = ScaleEffort(c.u1, opt_.dead_zone[0], 1.0 + f.magnitude);
        c.u2 = ScaleEffort(c.u2, opt_.dead_zone[1], 1.0 + f.magnitude);
        break;
      default:
        continue;
    }
    ++active_[static_cast<std::size_t>(f.kind)];
    altered = true;
  }
  if (altered) ++commands_altered_;
  applied_ = c;
  inner_.Write(k, c);
}

std::string FaultPlant::fault() const {
  if (std::string inner = inner_.fault(); !inner.empty()) return inner;
  if (!declared_) return {};
  return message_;
}

}  // namespace rigmpc
