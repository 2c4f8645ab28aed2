#pragma once
// Runs the rigmpc binary as a user would, for the commissioning tests: its exit status and what it
// printed (stdout and stderr together).
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../io/udp_helpers.hpp"

namespace rigmpc::test {

inline const std::string kSource = RIGMPC_SOURCE_DIR;

struct ProcessResult {
  int status{-1};
  std::string output;
};

inline ProcessResult RunRigmpc(const std::vector<std::string>& args) {
  std::string cmd = std::string("'") + RigmpcBinary() + "'";
  for (const std::string& a : args) cmd += " '" + a + "'";
  cmd += " 2>&1";
  ProcessResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), p)) > 0;) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

inline nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

}  // namespace rigmpc::test
