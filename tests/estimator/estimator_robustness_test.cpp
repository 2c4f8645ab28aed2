// Robustness of the update: missing, NaN and stale samples, spikes, the sensor fault, model
// switching at a sign change, and the real-time contract (noexcept, no allocation).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>

#include "estimator_test_util.hpp"

// Counting global allocation functions for this test executable: a scope counts what it allocates.
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

// The replacements pair malloc with free; GCC's -Wmismatched-new-delete does not see through them.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace rigmpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class CountAllocations {
 public:
  CountAllocations() {
    g_allocations = 0;
    g_counting = true;
  }
  ~CountAllocations() { g_counting = false; }
  long count() const { return g_allocations.load(); }
};

// A steady shaft at 3 V for the estimator, fed its own model's prediction (noise-free).
SpeedEstimator Converged(EstimatorConfig c = test::ShippedEstimator()) {
  SpeedEstimator est(test::ShippedPlant(), c);
  const DiscreteScalarModel& m = est.model(Region::kPositive);
  const double u1 = 3.0 * (1.0 - m.Ad) / m.Bd(0);
  est.Reset(3.0, 0.0);
  for (int k = 0; k < 2000; ++k) est.Update(3.0, true, u1, 0.0);
  return est;
}
double HoldCommand(const SpeedEstimator& est) {
  const DiscreteScalarModel& m = est.model(Region::kPositive);
  return 3.0 * (1.0 - m.Ad) / m.Bd(0);
}

TEST(EstimatorRobustness, UpdateIsNoexcept) {
  static_assert(noexcept(std::declval<SpeedEstimator&>().Update(0.0, true, 0.0, 0.0)));
  static_assert(noexcept(std::declval<SpeedEstimator&>().Update(EstimatorSample{}, 0.0, 0.0)));
  static_assert(noexcept(std::declval<SpeedEstimator&>().Reset(0.0, 0.0)));
  SUCCEED();
}

TEST(EstimatorRobustness, UpdateAllocatesNothing) {
  const PlantConfig plant = test::ShippedPlant();
  const EmulatorConfig ec = test::ShippedEmulator();
  for (int variant = 0; variant < 3; ++variant) {
    EstimatorConfig c = test::ShippedEstimator();
    if (variant == 1) c.gain = KalmanGainMode::kTimeVarying;
    if (variant == 2) c.position.enabled = true;
    SpeedEstimator est(plant, c);
    RigEmulator emu(ec, plant.ts);
    emu.SetSpeed(2.0);
    long allocations = 0;
    {
      CountAllocations count;
      est.Reset(2.0, 0.0);
      for (int k = 0; k < 2000; ++k) {
        emu.Step(RigCommand{1.2, 0.0, k > 1000 ? 0.3 : 0.0, true});
        const RigMeasurement m = emu.Measure();
        EstimatorSample s;
        s.speed = k % 97 == 0 ? kNaN : (k % 89 == 0 ? m.speed + 2.0 : m.speed);
        s.speed_valid = k % 101 != 0;
        s.t = k % 83 == 0 ? 0.0 : m.t;
        s.position_valid = true;
        s.pos1 = m.pos1;
        s.pos2 = m.pos2;
        est.Update(s, 1.2, 0.0);
        est.Update(m.speed, true, 1.2, 0.0);
      }
      allocations = count.count();
    }
    EXPECT_EQ(allocations, 0) << variant;
  }
  // The counter itself works.
  long counted = 0;
  {
    CountAllocations count;
    void* p = ::operator new(16);  // a direct call: not elided like a new-expression may be
    counted = count.count();
    ::operator delete(p);
  }
  EXPECT_EQ(counted, 1);
}

TEST(EstimatorRobustness, MissingNaNAndStaleSamplesPredictOnly) {
  SpeedEstimator est = Converged();
  const double u1 = HoldCommand(est);
  EXPECT_EQ(est.Update(kNaN, true, u1, 0.0), EstimatorEvent::kPredictedOnly);
  EXPECT_EQ(est.Update(3.0, false, u1, 0.0), EstimatorEvent::kPredictedOnly);
  EXPECT_EQ(est.missing(), 2);
  EXPECT_NEAR(est.speed(), 3.0, 1e-9);  // the prediction of a converged model holds the speed
  EstimatorSample s;
  s.speed = 3.0;
  s.speed_valid = true;
  s.t = 1.0;
  EXPECT_EQ(est.Update(s, u1, 0.0), EstimatorEvent::kUpdated);
  s.speed = 10.0;  // the same time stamp again: stale, not used
  EXPECT_EQ(est.Update(s, u1, 0.0), EstimatorEvent::kPredictedOnly);
  s.t = 0.5;
  EXPECT_EQ(est.Update(s, u1, 0.0), EstimatorEvent::kPredictedOnly);
  EXPECT_EQ(est.stale(), 2);
  EXPECT_NEAR(est.speed(), 3.0, 1e-9);
  s.t = 1.005;
  s.speed = 3.0;
  EXPECT_EQ(est.Update(s, u1, 0.0), EstimatorEvent::kUpdated);
  EXPECT_FALSE(est.sensor_fault());
}

TEST(EstimatorRobustness, A2VoltSpikeIsRejectedAndBarelyMovesTheEstimate) {
  const PlantConfig plant = test::ShippedPlant();
  const EmulatorConfig ec = test::ShippedEmulator();
  for (double spike : {2.0, -2.0}) {
    RigEmulator emu(ec, plant.ts);
    emu.SetSpeed(3.0);
    const EstimatorConfig c = test::ShippedEstimator();
    SpeedEstimator with(plant, c), without(plant, c), skipped(plant, c);
    const double u1 = test::HoldingCommand(emu, 3.0);
    with.Reset(3.0);
    without.Reset(3.0);
    skipped.Reset(3.0);
    double worst = 0, worst_skipped = 0;
    for (int k = 0; k < 800; ++k) {
      emu.Step(RigCommand{u1, 0.0, 0.0, true});
      const double y = emu.Measure().speed;
      with.Update(k == 600 ? y + spike : y, true, u1, 0.0);
      without.Update(y, true, u1, 0.0);
      skipped.Update(y, k != 600, u1, 0.0);
      if (k >= 600) worst = std::max(worst, std::abs(with.speed() - without.speed()));
      worst_skipped = std::max(worst_skipped, std::abs(with.speed() - skipped.speed()));
    }
    EXPECT_EQ(with.rejected(), 1);
    std::printf("a %+.0f V spike moves the speed estimate by at most %.4f V\n", spike, worst);
    EXPECT_LT(worst, 0.05);
    EXPECT_LT(worst_skipped, 1e-12);  // rejected outright: as if the sample were missing
  }
}

TEST(EstimatorRobustness, ConsecutiveRejectionsMakeASensorFault) {
  EstimatorConfig c = test::ShippedEstimator();
  c.fault_after_rejections = 5;
  c.reacquire_after = 0;  // a dead sensor reads a constant: without re-acquisition it is rejected
  SpeedEstimator est = Converged(c);
  const double u1 = HoldCommand(est);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(est.Update(0.0, true, u1, 0.0), EstimatorEvent::kRejected);  // dead sensor
  EXPECT_FALSE(est.sensor_fault());
  est.Update(0.0, true, u1, 0.0);
  EXPECT_TRUE(est.sensor_fault());
  EXPECT_EQ(est.rejected(), 5);
  est.Update(3.0, true, u1, 0.0);  // a good sample clears it
  EXPECT_FALSE(est.sensor_fault());
  // Missing samples count towards it too.
  for (int k = 0; k < 5; ++k) est.Update(kNaN, false, u1, 0.0);
  EXPECT_TRUE(est.sensor_fault());
  est.Reset(3.0);
  EXPECT_FALSE(est.sensor_fault());
  EXPECT_EQ(est.rejected(), 0);
}

TEST(EstimatorRobustness, ConsistentOutOfGateSamplesAreReacquiredNotAFault) {
  // A fast transient the linear model misses gives innovations beyond the gate that agree with
  // each other: after reacquire_after of them the speed state takes the measurement.
  EstimatorConfig c = test::ShippedEstimator();
  c.fault_after_rejections = 5;
  c.reacquire_after = 3;
  SpeedEstimator est = Converged(c);
  const double u1 = HoldCommand(est);
  EXPECT_EQ(est.Update(4.5, true, u1, 0.0), EstimatorEvent::kRejected);
  EXPECT_EQ(est.Update(4.5, true, u1, 0.0), EstimatorEvent::kRejected);
  EXPECT_EQ(est.Update(4.5, true, u1, 0.0), EstimatorEvent::kReacquired);
  EXPECT_DOUBLE_EQ(est.speed(), 4.5);
  EXPECT_FALSE(est.sensor_fault());
  EXPECT_EQ(est.reacquired(), 1);
  // Alternating spikes are not consistent: they stay rejected.
  SpeedEstimator est2 = Converged(c);
  for (int k = 0; k < 6; ++k)
    EXPECT_EQ(est2.Update(k % 2 ? 6.0 : 0.0, true, u1, 0.0), EstimatorEvent::kRejected) << k;
  EXPECT_TRUE(est2.sensor_fault());
}

TEST(EstimatorRobustness, NoJumpWhenTheSpeedChangesSign) {
  // A noise-free shaft decelerating through zero (synthetic, the linear model's own trajectory
  // with a constant disturbance): the estimate's increments stay smooth across the switch.
  for (double blend : {0.05, 0.0}) {
    EstimatorConfig c = test::ShippedEstimator();
    c.region_blend = blend;
    SpeedEstimator est(test::ShippedPlant(), c);
    est.Reset(0.5, -0.8);
    double w = 0.5, prev_dw = 0, prev_dd = 0, prev_w = 0.5, prev_d = -0.8, worst_w = 0, worst_d = 0;
    for (int k = 0; k < 200; ++k) {
      const DiscreteScalarModel& m = est.model(RegionOf(w));
      w = m.Ad * w + m.Bd(0) * (0.0 - 0.8);  // decelerates at ~10 V/s through 0
      est.Update(w, true, 0.0, 0.0);
      const double dw = est.speed() - prev_w, dd = est.disturbance() - prev_d;
      if (k > 2) {
        worst_w = std::max(worst_w, std::abs(dw - prev_dw));
        worst_d = std::max(worst_d, std::abs(dd - prev_dd));
      }
      prev_dw = dw;
      prev_dd = dd;
      prev_w = est.speed();
      prev_d = est.disturbance();
    }
    EXPECT_LT(prev_w, -1.0);  // it did cross
    EXPECT_LT(worst_w, 2e-3) << blend;
    EXPECT_LT(worst_d, 2e-2) << blend;
    EXPECT_NEAR(est.disturbance(), -0.8, 0.05) << blend;
  }
}

}  // namespace
}  // namespace rigmpc
