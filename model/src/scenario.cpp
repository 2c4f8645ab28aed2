#include "rigmpc/model/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "rigmpc/model/hard_limits.hpp"

namespace rigmpc {
namespace {

double SegmentValue(const Segment& s, double t) noexcept {
  switch (s.kind) {
    case Segment::Kind::kHold:
      return s.value;
    case Segment::Kind::kRamp: {
      const double dt = t - s.t;
      const double dir = s.value >= s.start_value ? 1.0 : -1.0;
      const double v = s.start_value + dir * s.rate * dt;
      return dir > 0 ? std::min(v, s.value) : std::max(v, s.value);
    }
    case Segment::Kind::kSine:
      return s.offset + s.amplitude * std::sin(2.0 * std::numbers::pi * s.freq_hz * (t - s.t));
  }
  return 0.0;
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// limit: |value| bound [V]; nyquist: sines must stay below it [Hz].
Profile ParseProfile(const YamlNode& list, double limit, double nyquist) {
  std::vector<Segment> segments;
  for (const YamlNode& item : list.Items()) {
    item.CheckKeys({"t", "hold", "ramp", "sine"});
    Segment s;
    s.t = ReadNonNegative(item, "t");
    if (segments.empty() && s.t != 0.0) item["t"].Fail("the first entry must start at t = 0");
    if (!segments.empty() && s.t <= segments.back().t)
      item["t"].Fail("must be later than the previous entry's t");
    const int kinds = item.Has("hold") + item.Has("ramp") + item.Has("sine");
    if (kinds != 1) item.Fail("needs exactly one of hold, ramp, sine");
    if (item.Has("hold")) {
      s.kind = Segment::Kind::kHold;
      s.value = ReadInRange(item, "hold", -limit, limit);
    } else if (item.Has("ramp")) {
      const YamlNode r = item["ramp"];
      r.CheckKeys({"to", "rate"});
      s.kind = Segment::Kind::kRamp;
      s.value = ReadInRange(r, "to", -limit, limit);
      s.rate = ReadPositive(r, "rate");
    } else {
      const YamlNode r = item["sine"];
      r.CheckKeys({"offset", "amplitude", "freq_hz"});
      s.kind = Segment::Kind::kSine;
      s.offset = ReadInRange(r, "offset", -limit, limit);
      s.amplitude = ReadNonNegative(r, "amplitude");
      s.freq_hz = ReadPositive(r, "freq_hz");
      if (!(s.freq_hz < nyquist))
        r["freq_hz"].Fail("must be below the Nyquist frequency " + Num(nyquist) + " Hz of the sample time, got " +
                          Num(s.freq_hz));
      if (std::abs(s.offset) + s.amplitude > limit)
        r.Fail("offset + amplitude must stay within +-" + Num(limit));
    }
    if (!segments.empty()) s.start_value = SegmentValue(segments.back(), s.t);
    segments.push_back(s);
  }
  if (segments.empty()) list.Fail("needs at least one entry");
  return Profile(std::move(segments));
}

}  // namespace

Profile::Profile(std::vector<Segment> segments) : segments_(std::move(segments)) {}

double Profile::Value(double t) const noexcept {
  if (segments_.empty()) return 0.0;
  // The last segment that starts at or before t.
  auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                             [](double tt, const Segment& s) { return tt < s.t; });
  if (it == segments_.begin()) return SegmentValue(segments_.front(), t);
  return SegmentValue(*(it - 1), t);
}

void Scenario::Preview(double t0, double ts, std::span<double> out) const noexcept {
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = reference.Value(t0 + ts * static_cast<double>(i + 1));
}

long Scenario::Ticks(double ts) const noexcept { return std::lround(duration / ts); }

Scenario ParseScenario(const YamlNode& root, const std::string& name, const ScenarioLimits& limits) {
  root.CheckKeys({"duration", "description", "reference", "brake", "faults", "open_loop"});
  Scenario s;
  s.name = name;
  s.duration = ReadInRange(root, "duration", 0.01, 3600.0);
  if (auto d = root.Optional("description")) s.description = d->AsString();
  const double nyquist = 0.5 / limits.ts;
  if (auto ol = root.Optional("open_loop")) {
    ol->CheckKeys({"u1", "u2"});
    s.open_loop = true;
    s.u1 = ol->Has("u1") ? ParseProfile((*ol)["u1"], kDriveRating, nyquist) : Profile({Segment{}});
    s.u2 = ol->Has("u2") ? ParseProfile((*ol)["u2"], kDriveRating, nyquist) : Profile({Segment{}});
  }
  // A reference past the speed limit is not feasible, a brake command past 5 V a typo.
  const double speed_limit = std::min(limits.speed_limit, kSpeedLimit);
  s.reference = s.open_loop && !root.Has("reference") ? Profile({Segment{}})
                                                      : ParseProfile(root["reference"], speed_limit, nyquist);
  s.brake = root.Has("brake") ? ParseProfile(root["brake"], kBrakeCommandMax, nyquist) : Profile({Segment{}});
  if (root.Has("faults")) s.faults = ParseFaultSchedule(root["faults"]);
  return s;
}

Scenario LoadScenario(const std::string& path, const ScenarioLimits& limits) {
  return ParseScenario(YamlNode::LoadFile(path), std::filesystem::path(path).stem().string(), limits);
}

}  // namespace rigmpc
