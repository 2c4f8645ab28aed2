#include "run_learnt.hpp"

#include "format_number.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <ostream>
#include <stdexcept>

namespace rigmpc::app {
namespace {

std::string Describe(const LearntPlant& l) {
  return "delay " + Num(l.command_delay_ticks, 2) + " ticks, " + Num(100.0 * l.shaft_fraction, 0) +
         " % of the friction on the shaft, size " + Num(100.0 * l.friction_size, 0) + " % of the config's";
}

}  // namespace

std::optional<LearntPlant> ReadLearnt(const std::string& path, double ts, std::ostream& log) {
  if (path.empty()) return std::nullopt;
  const std::filesystem::path dir = std::filesystem::absolute(path).parent_path();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir) || ::access(dir.c_str(), W_OK) != 0)
    throw std::invalid_argument("--learnt: cannot write to " + dir.string() + " (" +
                                (ec ? ec.message() : std::string(std::strerror(errno))) + ")");
  if (!std::filesystem::exists(path)) {
    log << "rigmpc: learnt: " << path << " does not exist yet: starting from the config, writing it at the end\n";
    return std::nullopt;
  }
  const LearntPlant l = LoadLearntPlant(path);
  if (std::abs(l.ts - ts) > 1e-9 * ts)
    throw std::invalid_argument("--learnt: " + path + ": ts: learnt at " + Num(l.ts, 4) + " s ticks, plant.ts is " +
                                Num(ts, 4) + " s (the delay is counted in ticks): delete the file or run without it");
  log << "rigmpc: learnt: starting from " << path << " (" << Describe(l) << ")\n";
  return l;
}

void WriteLearnt(const std::string& path, const SpeedEstimator& estimator, StopReason reason, std::ostream& out,
                 std::ostream& log) {
  if (path.empty()) return;
  if (IsFault(reason)) {
    out << "learnt: " << path << " left as it was (the run ended on a fault: " << ToString(reason) << ")\n";
    return;
  }
  const LearntPlant l = estimator.learnt();
  try {
    SaveLearntPlant(l, path);
  } catch (const std::runtime_error& e) {
    log << "rigmpc: warning: learnt: " << e.what() << "\n";
    return;
  }
  out << "learnt: " << path << " (" << Describe(l) << ")\n";
}

}  // namespace rigmpc::app
