#pragma once
// The live console's server (docs/console.md): serves the page, streams the run's ticks to every
// open page as Server-Sent Events and writes the operator's input into the loop's mailbox. It runs
// on its own threads (an HTTP worker pool and a pump that drains the ConsoleFeed); the loop never
// waits for it, and a slow or vanished browser only ever holds a worker of the pool.
//
// HTTP API (JSON bodies of at most 1 KiB; 400 bad value, 401 token missing or wrong, 403 viewing
// from another host without the token, 409 no operator input (a replay, or the run is over),
// 413 body too large, 503 too many streams):
//   GET  /                    the page            GET /api/state    the run's state
//   GET  /api/stream          SSE: "tick" events (arrays of samples), one "end" event
//   GET  /api/metrics         the run's metrics (404 until it ends)
//   GET  /log.csv             the run log, when the run writes one
//   POST /api/setpoint {"r": V}          POST /api/brake {"brake": V}
//   POST /api/mode {"manual": bool}      POST /api/pause {"paused": bool}
//   POST /api/stop {}                    the supervisor's safe stop (always honoured)
// Security: loopback by default. With a token (given, or drawn at random for a non-loopback bind)
// every POST must carry it (header X-Rigmpc-Token or ?token=), and viewing from another host too.

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "rigmpc/console/console_feed.hpp"
#include "rigmpc/control/operator_input.hpp"

namespace httplib {
class Server;
class DataSink;
struct Response;
}

namespace rigmpc {

struct ConsoleOptions {
  std::string host{"127.0.0.1"};
  int port{8080};              // 0: any free port (tests)
  std::string token;           // empty: none on loopback; drawn at random for another bind
  std::string title;           // e.g. "mpc on emulator, demo"
  std::string log_path;        // served as /log.csv when set
  double history_s{10.0};      // what a newly opened page receives first
  double sample_period_s{0.02};
  int max_streams{32};
  int workers{48};             // HTTP worker threads: streams plus short requests
};

/// "[HOST:]PORT" -> host and port; throws std::invalid_argument naming the value.
void ParseConsoleAddress(const std::string& spec, ConsoleOptions& out);
bool IsLoopbackHost(const std::string& host);

class ConsoleServer {
 public:
  /// `input` null: a replay, no operator input (409).
  ConsoleServer(ConsoleOptions options, ConsoleFeed& feed, OperatorInput* input);
  ~ConsoleServer();
  ConsoleServer(const ConsoleServer&) = delete;
  ConsoleServer& operator=(const ConsoleServer&) = delete;

  /// Binds and starts the threads; throws std::runtime_error naming the address when it cannot bind.
  void Start();
  /// The run is over: its metrics (a JSON object), the stop reason; streams get an "end" event.
  void Finish(const std::string& metrics_json, const std::string& stop_reason);
  void Stop();

  int port() const noexcept { return port_; }
  const std::string& token() const noexcept { return options_.token; }
  std::string url() const;
  long unauthorized() const noexcept { return unauthorized_.load(); }
  long bad_requests() const noexcept { return bad_requests_.load(); }
  long streams_refused() const noexcept { return streams_refused_.load(); }

 private:
  struct State;
  void Routes();
  void Pump();
  bool StreamSome(long& cursor, httplib::DataSink& sink);
  void Count(httplib::Response& res);

  ConsoleOptions options_;
  ConsoleFeed& feed_;
  OperatorInput* input_;
  std::unique_ptr<httplib::Server> server_;
  std::unique_ptr<State> state_;
  std::thread listener_, pump_;
  std::atomic<bool> stopping_{false};
  int port_{0};
  std::atomic<long> unauthorized_{0}, bad_requests_{0}, streams_refused_{0};
};

}  // namespace rigmpc
