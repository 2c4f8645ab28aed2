#include "plant_yaml.hpp"

#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace rigmpc::app {
namespace {

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// The last step of each direction of `motor` (0: positive speed, 1: negative), or null.
std::array<const IdentifiedStep*, 2> StepsOf(const std::vector<IdentifiedStep>& steps, int motor) {
  std::array<const IdentifiedStep*, 2> found{nullptr, nullptr};
  for (const IdentifiedStep& s : steps)
    if (s.motor == motor) found[s.model.op_speed > 0 ? 0 : 1] = &s;
  return found;
}

void ModelLine(std::ostream& y, const char* key, const FirstOrderModel& f, const IdentifiedStep* step) {
  y << "      " << key << ": {A0: " << Fmt("%.3f", f.A0) << ", tau: " << Fmt("%.4f", f.tau)
    << ", op_command: " << Fmt("%.4f", f.op_command) << ", op_speed: " << Fmt("%.4f", f.op_speed) << "}   # "
    << f.name << (step ? ", identified, R^2 " + Fmt("%.5f", step->fit.r2) : std::string(", configured")) << "\n";
}

void MotorYaml(std::ostream& y, const Identified& found, const MotorConfig& m, int motor) {
  const std::size_t i = static_cast<std::size_t>(motor - 1);
  const std::array<const IdentifiedStep*, 2> steps = StepsOf(found.steps, motor);
  double dz = 0;
  int n = 0;
  for (const IdentifiedStep* s : steps)
    if (s) {
      dz += s->implied_dead_zone();
      ++n;
    }
  y << "    - command_limits: [" << m.command_min << ", " << m.command_max << "]\n"
    << "      dead_zone: " << Fmt("%.4f", n ? dz / n : m.dead_zone)
    << (n ? "     # identified: mean of |op_command| - |op_speed| / A0\n" : "     # configured\n");
  ModelLine(y, "positive", steps[0] ? steps[0]->model : m.positive, steps[0]);
  ModelLine(y, "negative", steps[1] ? steps[1]->model : m.negative, steps[1]);

  const bool measured = found.characteristic[i];
  const MotorConfig& source = measured ? found.characteristics.motors[i] : m;
  // Per direction: the measured characteristic, else the configured one unless a step model replaced it.
  const std::array<const std::vector<CharacteristicPoint>*, 2> points{&source.characteristic_positive,
                                                                      &source.characteristic_negative};
  std::array<bool, 2> write{};
  bool dropped = false;
  for (std::size_t d = 0; d < 2; ++d) {
    write[d] = (measured || !steps[d]) && !points[d]->empty();
    dropped = dropped || (!measured && steps[d] && !points[d]->empty());
  }
  if (dropped)
    y << "      # the configured static_characteristic of a re-identified direction is left out (it was measured\n"
         "      # on another plant): `rigmpc identify --experiment static --config THIS --write THIS` measures it\n";
  if (!write[0] && !write[1]) {
    if (measured) y << "      # static_characteristic: too few unsaturated moving points; the dead zone is used\n";
    return;
  }
  y << "      static_characteristic:   # "
    << (measured ? "identified: steady speed from motion [command V, speed V], unsaturated" : "configured") << "\n";
  if (write[0]) y << "        positive: " << CharacteristicYaml(*points[0]) << "\n";
  if (write[1]) y << "        negative: " << CharacteristicYaml(*points[1]) << "\n";
}

}  // namespace

std::string CharacteristicYaml(const std::vector<CharacteristicPoint>& points) {
  std::string s = "[";
  for (const CharacteristicPoint& p : points)
    s += (s.size() > 1 ? ", [" : "[") + Fmt("%.3f", p.command) + ", " + Fmt("%.3f", p.speed) + "]";
  return s + "]";
}

std::string PlantYaml(const Identified& found, const PlantConfig& base, const std::string& how) {
  std::ostringstream y;
  y << "plant:\n"
    << "  # identified by `" << how << "`; what it did not identify is the configuration's ('configured')\n"
    << "  ts: " << base.ts << "\n  speed_limit: " << base.speed_limit
    << "\n  command_delay_ticks: " << base.command_delay_ticks << "\n  friction: "
    << (base.friction_on_shaft ? "shaft" : "per_drive") << "\n  motors:\n";
  for (int motor = 1; motor <= 2; ++motor) MotorYaml(y, found, base.motors[static_cast<std::size_t>(motor - 1)], motor);
  return y.str();
}

std::string ReplacePlantSection(const std::string& base_text, const std::string& plant_yaml) {
  std::vector<std::string> lines;
  std::istringstream in(base_text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  auto top_level_key = [&](std::size_t i) {
    const std::string& l = lines[i];
    return !l.empty() && l[0] != ' ' && l[0] != '#' && l[0] != '\t';
  };
  std::size_t begin = 0;
  while (begin < lines.size() && !(top_level_key(begin) && lines[begin].rfind("plant:", 0) == 0)) ++begin;
  if (begin == lines.size()) throw std::invalid_argument("the rig config has no top-level 'plant:' section");
  std::size_t end = begin + 1;
  while (end < lines.size() && !top_level_key(end)) ++end;
  // Blank and column-0 comment lines right before the next section are that section's.
  while (end > begin + 1 && (lines[end - 1].empty() || lines[end - 1][0] == '#')) --end;
  std::ostringstream out;
  for (std::size_t i = 0; i < begin; ++i) out << lines[i] << "\n";
  out << plant_yaml;
  for (std::size_t i = end; i < lines.size(); ++i) out << lines[i] << "\n";
  return out.str();
}

}  // namespace rigmpc::app
