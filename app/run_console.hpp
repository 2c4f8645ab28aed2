#pragma once
// `rigmpc run --console`: the live console beside the loop (console/): the feed that the loop's
// status listener becomes, the operator's mailbox the loop reads, and the server on its own threads.
#include <chrono>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "rigmpc/console/console_feed.hpp"
#include "rigmpc/console/console_server.hpp"
#include "rigmpc/control/operator_input.hpp"

namespace rigmpc::app {

class RunConsole {
 public:
  /// `address` "[HOST:]PORT" (empty: 127.0.0.1:8080); `next` gets every tick (the status line).
  RunConsole(const std::string& address, const std::string& token, const std::string& title,
             const std::string& log_path, double speed_limit, double brake_limit, StatusListener* next)
      : feed_(4, next) {
    ConsoleOptions o;
    ParseConsoleAddress(address.empty() ? "127.0.0.1:8080" : address, o);
    o.token = token;
    o.title = title;
    o.log_path = log_path;
    input_.speed_limit = speed_limit;
    input_.brake_limit = brake_limit;
    server_ = std::make_unique<ConsoleServer>(o, feed_, &input_);
    server_->Start();
    std::cerr << "rigmpc: console at " << server_->url() << "\n";
  }
  StatusListener* listener() noexcept { return &feed_; }
  const OperatorInput& input() const noexcept { return input_; }
  /// The run is over: the page gets the metrics; the server stays up `linger_s` for it.
  void Finish(const std::string& metrics_json, const std::string& stop_reason, double linger_s) {
    server_->Finish(metrics_json, stop_reason);
    if (linger_s > 0) {
      std::cerr << "rigmpc: console stays up for " << linger_s << " s (" << server_->url() << ")\n";
      std::this_thread::sleep_for(std::chrono::duration<double>(linger_s));
    }
    server_->Stop();
  }

 private:
  ConsoleFeed feed_;
  OperatorInput input_;
  std::unique_ptr<ConsoleServer> server_;
};

}  // namespace rigmpc::app
