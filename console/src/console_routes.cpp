// The console's HTTP routes (the API in console_server.hpp).
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "console_page.hpp"
#include "console_state.hpp"
#include "rigmpc/control/supervisor.hpp"

namespace rigmpc {

using console_detail::Reply;
using namespace std::chrono_literals;

namespace {

std::string TokenOf(const httplib::Request& req) {
  if (req.has_header("X-Rigmpc-Token")) return req.get_header_value("X-Rigmpc-Token");
  return req.has_param("token") ? req.get_param_value("token") : std::string();
}

// A JSON object body, or a 400.
bool ParseBody(const httplib::Request& req, httplib::Response& res, nlohmann::json& out) {
  out = nlohmann::json::parse(req.body, nullptr, false);
  if (out.is_discarded() || !out.is_object()) {
    Reply(res, 400, "the body must be a JSON object");
    return false;
  }
  return true;
}

// body[key] as a finite number within [lo, hi], or a 400 that says why.
bool ReadNumber(const nlohmann::json& body, const char* key, double lo, double hi, httplib::Response& res,
                double& out) {
  const auto it = body.find(key);
  if (it == body.end() || !it->is_number()) {
    Reply(res, 400, std::string("\"") + key + "\" must be a number");
    return false;
  }
  out = it->get<double>();
  if (!std::isfinite(out) || out < lo || out > hi) {
    Reply(res, 400, std::string("\"") + key + "\" must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return false;
  }
  return true;
}

bool ReadBool(const nlohmann::json& body, const char* key, httplib::Response& res, bool& out) {
  const auto it = body.find(key);
  if (it == body.end() || !it->is_boolean()) {
    Reply(res, 400, std::string("\"") + key + "\" must be true or false");
    return false;
  }
  out = it->get<bool>();
  return true;
}

}  // namespace

void ConsoleServer::Routes() {
  httplib::Server& s = *server_;
  State& st = *state_;
  // Viewing: from loopback always, from another host with the token.
  auto may_view = [this](const httplib::Request& req, httplib::Response& res) {
    if (IsLoopbackHost(req.remote_addr) || (!options_.token.empty() && console_detail::SameToken(TokenOf(req), options_.token)))
      return true;
    ++unauthorized_;
    Reply(res, 403, "viewing from another host needs the token");
    return false;
  };
  // Changing: with the token when there is one, and only while the run can take input.
  auto may_change = [this, &st](const httplib::Request& req, httplib::Response& res) {
    if (!options_.token.empty() && !console_detail::SameToken(TokenOf(req), options_.token)) {
      ++unauthorized_;
      Reply(res, 401, "this request needs the console's token");
      return false;
    }
    std::lock_guard<std::mutex> lock(st.mutex);
    if (!input_ || st.finished) {
      Reply(res, 409, input_ ? "the run is over" : "a replay takes no operator input");
      return false;
    }
    return true;
  };

  s.Get("/", [this, may_view](const httplib::Request& req, httplib::Response& res) {
    if (may_view(req, res)) res.set_content(ConsolePageHtml(), "text/html; charset=utf-8");
  });
  s.Get("/dygraph.min.js", [&st](const httplib::Request&, httplib::Response& res) {
    if (st.dygraphs_js.empty()) return Reply(res, 404, "libjs-dygraphs is not installed");
    res.set_content(st.dygraphs_js, "application/javascript");
  });
  s.Get("/dygraph.min.css", [&st](const httplib::Request&, httplib::Response& res) {
    res.set_content(st.dygraphs_css, "text/css");
  });
  s.Get("/api/state", [this, &st, may_view](const httplib::Request& req, httplib::Response& res) {
    if (!may_view(req, res)) return;
    nlohmann::json j;
    std::lock_guard<std::mutex> lock(st.mutex);
    j["title"] = options_.title;
    j["running"] = !st.finished;
    j["stop_reason"] = st.stop_reason;
    j["operator_input"] = input_ != nullptr;
    j["token_required"] = !options_.token.empty();
    j["log"] = !options_.log_path.empty();
    j["dropped"] = feed_.dropped();
    if (st.have_last) {
      j["t"] = st.last.record.t;
      j["supervisor_state"] = st.last.record.supervisor_state;
      j["deadline_misses"] = st.last.deadline_misses;
    }
    if (input_) {
      j["manual"] = input_->manual.load();
      j["paused"] = input_->paused.load();
      j["setpoint"] = input_->setpoint.load();
      j["brake"] = input_->brake.load();
      j["stop_requested"] = input_->stop.load();
      j["speed_limit"] = input_->speed_limit;
      j["brake_limit"] = input_->brake_limit;
    }
    res.set_content(j.dump(), "application/json");
  });
  s.Get("/api/metrics", [&st, may_view](const httplib::Request& req, httplib::Response& res) {
    if (!may_view(req, res)) return;
    std::lock_guard<std::mutex> lock(st.mutex);
    if (!st.finished) return Reply(res, 404, "the run is not over");
    res.set_content(st.metrics_json, "application/json");
  });
  s.Get("/log.csv", [this, may_view](const httplib::Request& req, httplib::Response& res) {
    if (!may_view(req, res)) return;
    if (options_.log_path.empty()) return Reply(res, 404, "this run writes no log (rigmpc run --log FILE)");
    std::ifstream in(options_.log_path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    res.set_content(text.str(), "text/csv");
  });
  s.Get("/api/stream", [this, &st, may_view](const httplib::Request& req, httplib::Response& res) {
    if (!may_view(req, res)) return;
    if (st.streams.fetch_add(1) >= options_.max_streams) {
      st.streams.fetch_sub(1);
      ++streams_refused_;
      return Reply(res, 503, "too many open pages");
    }
    auto cursor = std::make_shared<long>(-1);
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, &st, cursor](std::size_t, httplib::DataSink& sink) { return StreamSome(*cursor, sink); },
        [&st](bool) { st.streams.fetch_sub(1); });
  });

  // A POST that sets one mailbox field: the token and run checks, the body, then `apply` (which
  // reads and checks its field, or answers 400 and returns false).
  auto post = [this, may_change, &s](const char* path, auto apply) {
    s.Post(path, [this, may_change, apply](const httplib::Request& req, httplib::Response& res) {
      nlohmann::json body;
      if (!may_change(req, res) || !ParseBody(req, res, body) || !apply(body, res)) return Count(res);
      res.set_content(R"({"ok":true})", "application/json");
    });
  };
  post("/api/setpoint", [this](const nlohmann::json& body, httplib::Response& res) {
    double r = 0.0;
    if (!ReadNumber(body, "r", -input_->speed_limit, input_->speed_limit, res, r)) return false;
    input_->setpoint.store(r);
    return true;
  });
  post("/api/brake", [this](const nlohmann::json& body, httplib::Response& res) {
    double b = 0.0;
    if (!ReadNumber(body, "brake", 0.0, input_->brake_limit, res, b)) return false;
    input_->brake.store(b);
    return true;
  });
  post("/api/mode", [this](const nlohmann::json& body, httplib::Response& res) {
    bool manual = false;
    if (!ReadBool(body, "manual", res, manual)) return false;
    input_->manual.store(manual);
    return true;
  });
  post("/api/pause", [this](const nlohmann::json& body, httplib::Response& res) {
    bool paused = false;
    if (!ReadBool(body, "paused", res, paused)) return false;
    input_->paused.store(paused);
    return true;
  });
  // The stop needs no token and works after the end too: stopping is always safe.
  s.Post("/api/stop", [this](const httplib::Request&, httplib::Response& res) {
    if (input_) input_->stop.store(true);
    res.set_content(R"({"ok":true})", "application/json");
  });
}

void ConsoleServer::Count(httplib::Response& res) {
  if (res.status == 400) ++bad_requests_;
}

// One chunk of the event stream: the samples after `cursor` (first the whole history), an "end"
// event once the run is over, a comment every second to notice a closed page. false ends the stream.
bool ConsoleServer::StreamSome(long& cursor, httplib::DataSink& sink) {
  State& st = *state_;
  std::string chunk;
  bool end = false;
  {
    std::unique_lock<std::mutex> lock(st.mutex);
    st.changed.wait_for(lock, 1s, [&] { return stopping_.load() || st.finished || st.next_seq > cursor + 1; });
    if (stopping_.load()) return false;
    std::string data;
    for (const State::Entry& e : st.history) {
      if (e.seq <= cursor) continue;
      data += data.empty() ? "[" : ",";
      data += e.json;
      cursor = e.seq;
    }
    if (!data.empty()) chunk = "event: tick\ndata: " + data + "]\n\n";
    if (st.finished) {
      chunk += "event: end\ndata: {\"stop_reason\":" + nlohmann::json(st.stop_reason).dump() +
               ",\"metrics\":" + (st.metrics_json.empty() ? std::string("null") : st.metrics_json) + "}\n\n";
      end = true;
    }
  }
  if (chunk.empty()) chunk = ": idle\n\n";
  if (!sink.is_writable() || !sink.write(chunk.data(), chunk.size())) return false;
  if (end) sink.done();
  return true;
}

}  // namespace rigmpc
