#pragma once
// The console server's shared state and the helpers its routes use (internal to console/).
// Eigen (through the loop's headers) before httplib.h: httplib pulls in <resolv.h>, whose `_res`
// macro breaks Eigen's headers.
#include "rigmpc/console/console_server.hpp"

#include <httplib.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

namespace rigmpc {

struct ConsoleServer::State {
  struct Entry {
    long seq;
    std::string json;
  };
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<Entry> history;  // the last history_s of samples, serialized by the pump
  long next_seq{0};
  ConsoleSample last{};
  bool have_last{false};
  bool finished{false};
  std::string metrics_json;
  std::string stop_reason;
  std::atomic<int> streams{0};
  std::string dygraphs_js, dygraphs_css;
};


namespace console_detail {

inline bool SameToken(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned>(a[i] ^ b[i]);
  return diff == 0;
}

inline void Reply(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_content(nlohmann::json({{"error", message}}).dump(), "application/json");
}

}  // namespace console_detail
}  // namespace rigmpc
