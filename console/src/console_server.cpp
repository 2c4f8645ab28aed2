#include "rigmpc/console/console_server.hpp"

#include <httplib.h>

#include <pthread.h>
#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "console_state.hpp"

namespace rigmpc {

using namespace std::chrono_literals;

namespace {

std::string RandomToken() {
  std::random_device rd;
  char buf[33];
  for (int i = 0; i < 4; ++i) std::snprintf(buf + 8 * i, 9, "%08x", static_cast<unsigned>(rd()));
  return std::string(buf, 32);
}

std::string ReadFileOrEmpty(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A number for JSON: NaN and infinities (a missing sample) are null.
void Put(std::string& out, const char* key, double v) {
  char buf[48];
  if (std::isfinite(v)) std::snprintf(buf, sizeof(buf), "\"%s\":%.5g,", key, v);
  else std::snprintf(buf, sizeof(buf), "\"%s\":null,", key);
  out += buf;
}

std::string SampleJson(const ConsoleSample& s) {
  const TickRecord& r = s.record;
  std::string j = "{";
  Put(j, "t", r.t);
  Put(j, "r", r.r);
  Put(j, "y", r.y);
  Put(j, "yh", r.y_hat);
  Put(j, "d", r.d_hat);
  Put(j, "u1", r.u1);
  Put(j, "u2", r.u2);
  Put(j, "b", r.brake);
  Put(j, "c", r.solve_us);
  Put(j, "l", r.late_us);
  Put(j, "s", r.supervisor_state);
  Put(j, "m", static_cast<double>(s.deadline_misses));
  j.back() = '}';
  return j;
}

}  // namespace

bool IsLoopbackHost(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0 || host == "::ffff:127.0.0.1";
}

void ParseConsoleAddress(const std::string& spec, ConsoleOptions& out) {
  if (spec.empty()) return;
  const std::size_t colon = spec.rfind(':');
  const std::string host = colon == std::string::npos ? out.host : spec.substr(0, colon);
  const std::string port = colon == std::string::npos ? spec : spec.substr(colon + 1);
  char* end = nullptr;
  const long p = std::strtol(port.c_str(), &end, 10);
  if (port.empty() || *end != '\0' || p < 0 || p > 65535 || host.empty())
    throw std::invalid_argument("--console " + spec + ": expected [HOST:]PORT with PORT in 0..65535");
  out.host = host;
  out.port = static_cast<int>(p);
}

ConsoleServer::ConsoleServer(ConsoleOptions options, ConsoleFeed& feed, OperatorInput* input)
    : options_(std::move(options)), feed_(feed), input_(input), server_(std::make_unique<httplib::Server>()),
      state_(std::make_unique<State>()) {
  if (options_.token.empty() && !IsLoopbackHost(options_.host)) options_.token = RandomToken();
  state_->dygraphs_js = ReadFileOrEmpty(std::string(RIGMPC_DYGRAPHS_DIR) + "/dygraph.min.js");
  state_->dygraphs_css = ReadFileOrEmpty(std::string(RIGMPC_DYGRAPHS_DIR) + "/dygraph.min.css");
}

ConsoleServer::~ConsoleServer() { Stop(); }

std::string ConsoleServer::url() const {
  std::string u = "http://" + options_.host + ":" + std::to_string(port_) + "/";
  if (!options_.token.empty()) u += "?token=" + options_.token;
  return u;
}

namespace {

// The server's threads get small stacks: a realtime loop's mlockall(MCL_FUTURE) would otherwise lock
// and fill RLIMIT_STACK (8 MiB) for each of them. Restores the process default when it goes.
class SmallThreadStacks {
 public:
  SmallThreadStacks() {
    have_old_ = pthread_getattr_default_np(&old_) == 0;
    pthread_attr_t small;
    pthread_attr_init(&small);
    pthread_attr_setstacksize(&small, 512 * 1024);
    pthread_setattr_default_np(&small);
    pthread_attr_destroy(&small);
  }
  ~SmallThreadStacks() {
    if (have_old_) {
      pthread_setattr_default_np(&old_);
      pthread_attr_destroy(&old_);
    }
  }

 private:
  pthread_attr_t old_{};
  bool have_old_{false};
};

}  // namespace

void ConsoleServer::Start() {
  const SmallThreadStacks small_stacks;
  const auto workers = static_cast<std::size_t>(std::max(options_.workers, options_.max_streams + 8));
  // The pool's threads start here (with the small stacks); httplib takes it over in listen.
  httplib::TaskQueue* pool = new httplib::ThreadPool(workers);
  server_->new_task_queue = [pool] { return pool; };
  server_->set_payload_max_length(1024);
  server_->set_read_timeout(5, 0);
  server_->set_write_timeout(2, 0);  // a page that stops reading holds its worker 2 s at most per write
  Routes();
  // httplib listens with a backlog of 5 (its build's CPPHTTPLIB_LISTEN_BACKLOG): a crowd of pages
  // opening at once would wait for SYN retries. listen() again on the bound socket raises it.
  int listen_fd = -1;
  server_->set_socket_options([&listen_fd](int sock) {
    httplib::default_socket_options(sock);
    listen_fd = sock;
  });
  port_ = options_.port == 0 ? server_->bind_to_any_port(options_.host)
                             : (server_->bind_to_port(options_.host, options_.port) ? options_.port : -1);
  if (port_ <= 0) {
    pool->shutdown();
    delete pool;
    throw std::runtime_error("console: cannot listen on " + options_.host + ":" + std::to_string(options_.port));
  }
  if (listen_fd >= 0) ::listen(listen_fd, 512);
  listener_ = std::thread([this] { server_->listen_after_bind(); });
  pump_ = std::thread([this] { Pump(); });
}

void ConsoleServer::Pump() {
  const auto keep = static_cast<std::size_t>(std::max(options_.history_s / options_.sample_period_s, 1.0));
  while (!stopping_.load()) {
    ConsoleSample s;
    bool any = false;
    {
      std::lock_guard<std::mutex> lock(state_->mutex);
      while (feed_.Pop(s)) {
        state_->history.push_back({state_->next_seq++, SampleJson(s)});
        if (state_->history.size() > keep) state_->history.pop_front();
        state_->last = s;
        state_->have_last = any = true;
      }
    }
    if (any) state_->changed.notify_all();
    std::this_thread::sleep_for(10ms);
  }
}

void ConsoleServer::Finish(const std::string& metrics_json, const std::string& stop_reason) {
  std::this_thread::sleep_for(30ms);  // the pump takes the last samples first
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->finished = true;
    state_->metrics_json = metrics_json;
    state_->stop_reason = stop_reason;
  }
  state_->changed.notify_all();
}

void ConsoleServer::Stop() {
  if (stopping_.exchange(true)) return;
  state_->changed.notify_all();
  server_->stop();
  if (listener_.joinable()) listener_.join();
  if (pump_.joinable()) pump_.join();
}

}  // namespace rigmpc
