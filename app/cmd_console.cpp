// rigmpc console --log FILE.csv: a finished run's log replayed in the live console's page, at the
// speed it ran (or faster), without operator input.
#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "command.hpp"
#include "rigmpc/console/console_feed.hpp"
#include "rigmpc/console/console_server.hpp"
#include "rigmpc/io/run_log.hpp"

namespace rigmpc::app {
namespace {

std::atomic<int> g_console_signals{0};
void OnConsoleSignal(int) { g_console_signals.fetch_add(1); }

struct ConsoleCliOptions {
  std::string log;
  std::string address;
  std::string token;
  double speed{1.0};
  double linger{-1.0};   // < 0: until SIGINT
};

// Feeds the records to the console at `speed` times their own pace.
void Replay(const std::vector<TickRecord>& records, ConsoleFeed& feed, double speed) {
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < records.size() && g_console_signals.load() == 0; ++k) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                              std::chrono::duration<double>(records[k].t / speed)));
    feed.OnTick(static_cast<long>(k), records[k], 0);
  }
}

int Run(const ConsoleCliOptions& opt) {
  const std::vector<TickRecord> records = ReadRunLog(opt.log, {true, nullptr});
  ConsoleOptions o;
  ParseConsoleAddress(opt.address.empty() ? "127.0.0.1:8080" : opt.address, o);
  o.token = opt.token;
  o.title = "replay of " + opt.log;
  o.log_path = opt.log;
  ConsoleFeed feed;
  ConsoleServer server(o, feed, nullptr);
  server.Start();
  std::signal(SIGINT, OnConsoleSignal);
  std::signal(SIGTERM, OnConsoleSignal);
  std::cerr << "rigmpc: console at " << server.url() << ": " << records.size() << " ticks of " << opt.log
            << " at " << opt.speed << "x (Ctrl-C ends)\n";
  Replay(records, feed, opt.speed);
  server.Finish("null", "end of the log");
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(std::max(opt.linger, 0.0));
  while (g_console_signals.load() == 0 && (opt.linger < 0 || std::chrono::steady_clock::now() < until))
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  server.Stop();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return kExitOk;
}

Runner SetUp(CLI::App& sub) {
  auto opt = std::make_shared<ConsoleCliOptions>();
  sub.add_option("--log", opt->log, "run log to replay (rigmpc run --log)")->required();
  sub.add_option("--console", opt->address, "[HOST:]PORT to serve on (default 127.0.0.1:8080)");
  sub.add_option("--console-token", opt->token, "token for viewing from another host (drawn at random for a non-loopback bind)");
  sub.add_option("--speed", opt->speed, "replay speed, a multiple of the log's own pace")->check(CLI::Range(0.01, 1000.0));
  sub.add_option("--linger", opt->linger, "seconds to keep serving after the replay (default: until Ctrl-C)");
  sub.footer("The page is the live console's (docs/console.md) without operator input.\n"
             "Example: rigmpc run --log out/run.csv && rigmpc console --log out/run.csv --speed 2");
  return [opt] { return Run(*opt); };
}

const Registration kRegistration{"console", "Replay a run log in the live console's page", &SetUp};

}  // namespace
}  // namespace rigmpc::app
