#include "run_learnt.hpp"

#include <filesystem>
#include <iomanip>
#include <ostream>
#include <sstream>

namespace rigmpc::app {
namespace {

std::string Num(double v, int prec) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}

std::string Describe(const LearntPlant& l) {
  return "delay " + Num(l.command_delay_ticks, 2) + " ticks, " + Num(100.0 * l.shaft_fraction, 0) +
         " % of the friction on the shaft, size " + Num(100.0 * l.friction_size, 0) + " % of the config's";
}

}  // namespace

std::optional<LearntPlant> ReadLearnt(const std::string& path, std::ostream& log) {
  if (path.empty()) return std::nullopt;
  if (!std::filesystem::exists(path)) {
    log << "rigmpc: learnt: " << path << " does not exist yet: starting from the config, writing it at the end\n";
    return std::nullopt;
  }
  const LearntPlant l = LoadLearntPlant(path);
  log << "rigmpc: learnt: starting from " << path << " (" << Describe(l) << ")\n";
  return l;
}

void WriteLearnt(const std::string& path, const SpeedEstimator& estimator, StopReason reason, std::ostream& out) {
  if (path.empty()) return;
  if (IsFault(reason)) {
    out << "learnt: " << path << " left as it was (the run ended on a fault: " << ToString(reason) << ")\n";
    return;
  }
  const LearntPlant l = estimator.learnt();
  SaveLearntPlant(l, path);
  out << "learnt: " << path << " (" << Describe(l) << ")\n";
}

}  // namespace rigmpc::app
