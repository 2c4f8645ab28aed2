#include "rigmpc/model/identify_log.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <istream>
#include <sstream>

#include "rigmpc/model/yaml_node.hpp"  // ConfigError

namespace rigmpc {
namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\"");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\"");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream s(line);
  while (std::getline(s, field, ',')) fields.push_back(Trim(field));
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

}  // namespace

IdentLog ParseIdentLog(std::istream& in, const std::string& name) {
  constexpr std::array<const char*, 4> kColumns{"t", "u1", "u2", "y"};
  std::string line;
  long line_no = 0;
  // The header: the first line that is not empty.
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_no;
    if (!Trim(line).empty()) {
      header = SplitCsv(line);
      break;
    }
  }
  if (header.empty()) throw ConfigError(name + ": empty log, expected a header with columns t,u1,u2,y");
  std::array<std::size_t, 4> index{};
  std::size_t needed = 0;
  for (std::size_t c = 0; c < kColumns.size(); ++c) {
    std::size_t i = 0;
    while (i < header.size() && header[i] != kColumns[c]) ++i;
    if (i == header.size())
      throw ConfigError(name + ":" + std::to_string(line_no) + ": missing column '" + kColumns[c] +
                        "' (the header needs t, u1, u2 and y)");
    index[c] = i;
    needed = std::max(needed, i + 1);
  }
  std::size_t status_column = 0;
  while (status_column < header.size() && header[status_column] != "sample_status") ++status_column;
  const bool has_status = status_column < header.size();
  if (has_status) needed = std::max(needed, status_column + 1);

  IdentLog log;
  long row = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    ++row;
    const std::string where = name + ":" + std::to_string(line_no) + ": row " + std::to_string(row) + ": ";
    const std::vector<std::string> fields = SplitCsv(line);
    if (fields.size() < needed)
      throw ConfigError(where + "expected " + std::to_string(header.size()) + " fields, got " +
                        std::to_string(fields.size()));
    // A run log's tick without a usable sample: y is NaN there, and the row says nothing.
    if (has_status && (fields[status_column] != "0" || fields[index[3]] == "nan")) continue;
    std::array<double, 4> v{};
    for (std::size_t c = 0; c < kColumns.size(); ++c) {
      const std::string& f = fields[index[c]];
      char* end = nullptr;
      errno = 0;
      v[c] = f.empty() ? NAN : std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size() || errno == ERANGE)
        throw ConfigError(where + kColumns[c] + ": not a number: '" + f + "'");
      if (!std::isfinite(v[c])) throw ConfigError(where + kColumns[c] + ": not a finite number: '" + f + "'");
    }
    if (!log.t.empty() && !(v[0] > log.t.back())) {
      std::ostringstream m;
      m << where << "t: time does not increase (" << v[0] << " after " << log.t.back() << ")";
      throw ConfigError(m.str());
    }
    log.Push(v[0], v[1], v[2], v[3]);
  }
  if (log.size() == 0) throw ConfigError(name + ": no data rows after the header");
  return log;
}

IdentLogSink::IdentLogSink(std::size_t capacity) {
  log_.t.reserve(capacity);
  log_.u1.reserve(capacity);
  log_.u2.reserve(capacity);
  log_.y.reserve(capacity);
}

void IdentLogSink::Push(const TickRecord& r) noexcept {
  if (!std::isfinite(r.y)) return;
  if (log_.t.size() == log_.t.capacity()) {
    ++dropped_;
    return;
  }
  log_.Push(r.t, r.u1, r.u2, r.y);
}

IdentLog LoadIdentLog(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ConfigError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(path + ": is a directory, expected a CSV log");
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot be read");
  return ParseIdentLog(in, path);
}

void WriteIdentLog(const IdentLog& log, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out << "t,u1,u2,y\n" << std::setprecision(10);
  for (std::size_t k = 0; k < log.size(); ++k)
    out << log.t[k] << ',' << log.u1[k] << ',' << log.u2[k] << ',' << log.y[k] << '\n';
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace rigmpc
