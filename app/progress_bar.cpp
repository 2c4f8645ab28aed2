#include "progress_bar.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace rigmpc::app {

ProgressBar::ProgressBar(std::string label, long ticks, double ts)
    : label_(std::move(label)), ticks_(std::max(ticks, 1L)), ts_(ts), enabled_(isatty(STDERR_FILENO) != 0) {
  if (enabled_) printer_ = std::thread([this] { PrintLoop(); });
}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::OnTick(long k, const TickRecord& r, long) noexcept {
  if (std::isfinite(r.y)) y_.store(r.y, std::memory_order_relaxed);
  k_.store(k, std::memory_order_release);
}

void ProgressBar::Draw(long k, double y) const {
  constexpr long kWidth = 30;
  const long done = std::clamp(k + 1, 0L, ticks_);
  const long filled = kWidth * done / ticks_;
  char bar[kWidth + 1];
  for (long i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
  bar[kWidth] = '\0';
  std::fprintf(stderr, "\r  %-14s [%s] %3ld%%  %7.1f / %.1f s  y %+6.2f V ", label_.c_str(), bar, 100 * done / ticks_,
               static_cast<double>(done) * ts_, static_cast<double>(ticks_) * ts_, y);
  std::fflush(stderr);
}

void ProgressBar::PrintLoop() {
  while (!stop_.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const long k = k_.load(std::memory_order_acquire);
    if (k >= 0) Draw(k, y_.load(std::memory_order_relaxed));
  }
}

void ProgressBar::Finish() {
  if (!enabled_ || stop_.exchange(true)) return;
  if (printer_.joinable()) printer_.join();
  std::fprintf(stderr, "\r%-90s\r", "");
  std::fflush(stderr);
}

}  // namespace rigmpc::app
