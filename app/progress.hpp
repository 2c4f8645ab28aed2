#pragma once
// A progress bar on stderr for the subcommands that run many scenarios; silent when stderr is not a
// terminal (CI logs), except for the closing line.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>

namespace rigmpc::app {

class Progress {
 public:
  Progress(long total, std::string command)
      : total_(std::max(total, 1L)), command_(std::move(command)), tty_(isatty(STDERR_FILENO) != 0) {}
  void Update(long done, const std::string& what) {
    if (!tty_) return;
    constexpr int kWidth = 32;
    const int filled = static_cast<int>(kWidth * std::min(done, total_) / total_);
    std::fprintf(stderr, "\r[%s%s] %3ld%% %-40s", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(kWidth - filled), '.').c_str(), 100 * done / total_,
                 what.substr(0, 40).c_str());
    std::fflush(stderr);
  }
  void Done(double seconds, long ticks) {
    if (tty_) std::fprintf(stderr, "\r%-90s\r", "");
    std::fprintf(stderr, "%s: %ld ticks in %.2f s (%.0f ticks/s)\n", command_.c_str(), ticks, seconds,
                 static_cast<double>(ticks) / std::max(seconds, 1e-9));
  }

 private:
  long total_;
  std::string command_;
  bool tty_;
};

}  // namespace rigmpc::app
