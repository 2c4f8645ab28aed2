// The live console's HTTP API against a realtime run on the emulator, without a browser: bad
// requests, bodies too large, missing and wrong tokens change nothing; 200 clients and a client
// that never reads leave the loop's deadlines alone; the stop always ends the run; a replay takes no
// input. (The page itself: tests/browser.)
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <pthread.h>
#include <sched.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "rigmpc/harness/closed_loop.hpp"
#include "rigmpc/console/console_feed.hpp"
#include "rigmpc/console/console_server.hpp"
#include "rigmpc/control/controller_factory.hpp"
#include "rigmpc/io/emulator_plant.hpp"
#include "rigmpc/model/yaml_node.hpp"

#include <httplib.h>  // after Eigen: its <resolv.h> defines `_res`, which Eigen's headers use

namespace rigmpc {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

using namespace std::chrono_literals;

const std::string kDir = RIGMPC_SOURCE_DIR;

// A realtime run of `seconds` at 2 V with the console beside it; stopped by the operator's stop.
class LiveRun {
 public:
  explicit LiveRun(const std::string& token = "", double seconds = 20.0)
      : rig_(LoadRigConfig(kDir + "/config/rig.yaml")),
        setup_(LoadSimulationSetup(rig_, kDir + "/config/emulator.yaml")),
        scenario_(ParseScenario(YamlNode::LoadString("duration: " + std::to_string(seconds) +
                                                         "\nreference:\n  - {t: 0.0, hold: 0.0}\n  - {t: 0.2, hold: 2.0}\n",
                                                     "live.yaml"),
                                "live")),
        emulator_(setup_.emulator, setup_.plant.ts), plant_(emulator_), controller_(MakeController("mpc", rig_)),
        sink_(static_cast<std::size_t>(scenario_.Ticks(setup_.plant.ts)) + 1000) {
    EstimatorConfig ec = setup_.estimator;
    ec.friction_model = controller_->uses_friction_model();
    estimator_ = std::make_unique<SpeedEstimator>(setup_.plant, ec);
    supervisor_ = std::make_unique<Supervisor>(setup_.supervisor, CommandLimits(setup_.plant), setup_.plant.ts);
    input_.speed_limit = setup_.plant.speed_limit;
    ConsoleOptions o;
    o.port = 0;
    o.token = token;
    o.title = "test";
    server_ = std::make_unique<ConsoleServer>(o, feed_, &input_);
    server_->Start();
    loop_ = std::thread([this] {
      // SCHED_FIFO where allowed (root, CI), without RequestRealtime's mlockall: this process also
      // holds the 220 test clients' threads.
      sched_param sp{};
      sp.sched_priority = 80;
      realtime_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
      LoopOptions lo;
      lo.clock = ClockMode::kRealtime;
      lo.ts = setup_.plant.ts;
      lo.status = &feed_;
      lo.operator_input = &input_;
      result_ = RunLoop(plant_, *estimator_, *controller_, *supervisor_, scenario_, lo, sink_);
      server_->Finish("{}", ToString(result_.reason));
    });
    std::this_thread::sleep_for(300ms);
  }
  ~LiveRun() { End(); }
  void End() {
    input_.stop = true;
    if (loop_.joinable()) loop_.join();
  }
  httplib::Client Client() const {
    httplib::Client c("127.0.0.1", server_->port());
    c.set_connection_timeout(10, 0);  // httplib listens with a backlog of 5: a crowd waits for SYN retries
    c.set_read_timeout(5, 0);
    return c;
  }
  ConsoleServer& server() { return *server_; }
  OperatorInput& input() { return input_; }
  const LoopResult& result() const { return result_; }
  const std::vector<TickRecord>& records() const { return sink_.records(); }
  bool realtime() const { return realtime_; }

 private:
  RigConfigFile rig_;
  SimulationSetup setup_;
  Scenario scenario_;
  RigEmulator emulator_;
  EmulatorPlant plant_;
  std::unique_ptr<Controller> controller_;
  std::unique_ptr<SpeedEstimator> estimator_;
  std::unique_ptr<Supervisor> supervisor_;
  VectorSink sink_;
  ConsoleFeed feed_;
  OperatorInput input_;
  std::unique_ptr<ConsoleServer> server_;
  std::thread loop_;
  LoopResult result_;
  std::atomic<bool> realtime_{false};
};

int PostStatus(httplib::Client& c, const std::string& path, const std::string& body, const httplib::Headers& h = {}) {
  const auto r = c.Post(path.c_str(), h, body, "application/json");
  return r ? r->status : -1;
}

TEST(ConsoleApi, BadRequestsAreRefusedAndChangeNothing) {
  LiveRun run;
  httplib::Client c = run.Client();
  EXPECT_EQ(PostStatus(c, "/api/setpoint", "not json"), 400);
  EXPECT_EQ(PostStatus(c, "/api/setpoint", "[1, 2]"), 400);
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": "3"})"), 400);
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": 6.6})"), 400);    // past the 6.5 V speed limit
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": 1e999})"), 400);  // not finite
  EXPECT_EQ(PostStatus(c, "/api/brake", R"({"brake": -0.1})"), 400);
  EXPECT_EQ(PostStatus(c, "/api/brake", R"({"brake": 5.5})"), 400);
  EXPECT_EQ(PostStatus(c, "/api/mode", R"({"manual": 1})"), 400);
  EXPECT_EQ(PostStatus(c, "/api/pause", R"({})"), 400);
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": 1.0, "pad": ")" + std::string(2000, 'x') + "\"}"), 413);
  EXPECT_EQ(PostStatus(c, "/api/nothing", "{}"), 404);
  EXPECT_EQ(run.input().setpoint.load(), 0.0);
  EXPECT_EQ(run.input().brake.load(), 0.0);
  EXPECT_FALSE(run.input().manual.load());
  EXPECT_FALSE(run.input().paused.load());
  EXPECT_EQ(run.server().bad_requests(), 9);
  // The good ones take effect, and the loop follows them.
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": 3.0})"), 200);
  EXPECT_EQ(PostStatus(c, "/api/mode", R"({"manual": true})"), 200);
  std::this_thread::sleep_for(200ms);
  run.End();
  bool followed = false;
  for (const TickRecord& r : run.records()) followed = followed || r.r == 3.0;
  EXPECT_TRUE(followed) << "the loop never took the operator's 3 V";
}

TEST(ConsoleApi, ATokenGuardsEveryChangeButTheStop) {
  LiveRun run("s3cret");
  httplib::Client c = run.Client();
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": 3.0})"), 401);
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": 3.0})", {{"X-Rigmpc-Token", "wrong"}}), 401);
  EXPECT_EQ(PostStatus(c, "/api/mode?token=s3cre", R"({"manual": true})"), 401);
  EXPECT_EQ(run.input().setpoint.load(), 0.0);
  EXPECT_FALSE(run.input().manual.load());
  EXPECT_EQ(run.server().unauthorized(), 3);
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": 3.0})", {{"X-Rigmpc-Token", "s3cret"}}), 200);
  EXPECT_EQ(PostStatus(c, "/api/mode?token=s3cret", R"({"manual": true})"), 200);
  EXPECT_EQ(run.input().setpoint.load(), 3.0);
  EXPECT_TRUE(run.input().manual.load());
  // Viewing from loopback needs no token; stopping never does.
  const auto state = c.Get("/api/state");
  ASSERT_TRUE(state);
  EXPECT_EQ(state->status, 200);
  EXPECT_EQ(PostStatus(c, "/api/stop", "{}"), 200);
  run.End();
  EXPECT_EQ(run.result().reason, StopReason::kOperator);
}

// A client that opens the stream and never reads, 200 clients at once and 20 open pages: the
// loop's ticks stay on time (it only ever copies a record into the feed's ring).
TEST(ConsoleApi, ManyClientsAndOneThatNeverReadsLeaveTheDeadlines) {
  LiveRun run;
  const int stalled = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(run.server().port()));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const int small = 1024;
  setsockopt(stalled, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
  ASSERT_EQ(connect(stalled, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  const std::string get = "GET /api/stream HTTP/1.1\r\nHost: x\r\n\r\n";
  ASSERT_EQ(send(stalled, get.data(), get.size(), 0), static_cast<ssize_t>(get.size()));

  std::atomic<int> ok{0}, ticks_seen{0};
  std::vector<std::thread> clients;
  for (int i = 0; i < 20; ++i)
    clients.emplace_back([&] {
      httplib::Client c = run.Client();
      const auto start = std::chrono::steady_clock::now();
      c.Get("/api/stream", [&](const char* data, std::size_t n) {
        if (std::string(data, n).find("event: tick") != std::string::npos) ++ticks_seen;
        return std::chrono::steady_clock::now() - start < 1500ms;
      });
    });
  for (int i = 0; i < 200; ++i)
    clients.emplace_back([&] {
      httplib::Client c = run.Client();
      if (const auto r = c.Get("/api/state"); r && r->status == 200) ++ok;
      else std::printf("client: %s\n", r ? std::to_string(r->status).c_str() : httplib::to_string(r.error()).c_str());
    });
  for (std::thread& t : clients) t.join();
  std::this_thread::sleep_for(2500ms);  // the stalled client's write timeout passes meanwhile
  httplib::Client c = run.Client();
  const auto after = c.Get("/api/state");
  run.End();
  close(stalled);
  EXPECT_EQ(ok.load(), 200);
  EXPECT_GE(ticks_seen.load(), 20);
  ASSERT_TRUE(after);
  EXPECT_EQ(after->status, 200);
  std::printf("console under load: %ld ticks, %ld deadline misses (SCHED_FIFO %s), %ld streams refused\n",
              run.result().ticks, run.result().deadline_misses, run.realtime() ? "granted" : "refused",
              run.server().streams_refused());
  // The deadlines are the Release build's to keep: under AddressSanitizer every tick runs several
  // times slower and the 220 client threads' shadow memory faults in beside it (3 of 885 ticks
  // late once in a -j2 run), which says nothing of the console. A loop that waited on the stalled
  // client would miss every tick of its write timeout (hundreds); the 220 threads and the test
  // that a -j2 run puts beside them on two cores cost a Release build up to 3 of 871.
  if (run.realtime() && !kSanitized) {
    EXPECT_LE(run.result().deadline_misses, run.result().ticks / 100);
  }
}

TEST(ConsoleApi, TheStopEndsTheRunAndNothingEnablesTheDrivesAfterIt) {
  LiveRun run;
  httplib::Client c = run.Client();
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": 4.0})"), 200);
  EXPECT_EQ(PostStatus(c, "/api/mode", R"({"manual": true})"), 200);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(PostStatus(c, "/api/stop", "{}"), 200);
  run.End();
  EXPECT_EQ(run.result().reason, StopReason::kOperator);
  EXPECT_FALSE(IsFault(run.result().reason));
  ASSERT_FALSE(run.records().empty());
  EXPECT_EQ(run.records().back().u1, 0.0);
  EXPECT_EQ(run.records().back().u2, 0.0);
  EXPECT_EQ(run.records().back().supervisor_state, static_cast<std::uint8_t>(SupervisorState::kStopped));
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": 2.0})"), 409);
  EXPECT_EQ(PostStatus(c, "/api/mode", R"({"manual": false})"), 409);
  const auto metrics = c.Get("/api/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_EQ(metrics->status, 200);
}

TEST(ConsoleApi, AReplayTakesNoInputAndStreamsWhatItIsFed) {
  ConsoleFeed feed(1);
  ConsoleOptions o;
  o.port = 0;
  ConsoleServer server(o, feed, nullptr);
  server.Start();
  httplib::Client c("127.0.0.1", server.port());
  EXPECT_EQ(PostStatus(c, "/api/setpoint", R"({"r": 1.0})"), 409);
  EXPECT_EQ(PostStatus(c, "/api/stop", "{}"), 200);  // harmless without a run
  for (long k = 0; k < 30; ++k) {
    TickRecord r;
    r.t = 0.005 * static_cast<double>(k);
    r.r = 1.0;
    feed.OnTick(k, r, 0);
  }
  std::this_thread::sleep_for(100ms);
  server.Finish("null", "end of the log");
  std::string stream;
  c.Get("/api/stream", [&](const char* data, std::size_t n) {
    stream.append(data, n);
    return stream.find("event: end") == std::string::npos;
  });
  EXPECT_NE(stream.find("event: tick"), std::string::npos) << stream;
  EXPECT_NE(stream.find("\"t\":0.145"), std::string::npos) << stream;  // the 30th sample
  EXPECT_NE(stream.find("end of the log"), std::string::npos) << stream;
  const auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_NE(page->body.find("rigmpcConsole"), std::string::npos);
}

TEST(ConsoleApi, AddressesAndTheTokenOfAnOpenBind) {
  ConsoleOptions o;
  ParseConsoleAddress("9000", o);
  EXPECT_EQ(o.host, "127.0.0.1");
  EXPECT_EQ(o.port, 9000);
  ParseConsoleAddress("0.0.0.0:8081", o);
  EXPECT_EQ(o.host, "0.0.0.0");
  EXPECT_EQ(o.port, 8081);
  for (const char* bad : {"abc", "1:99999", ":80", "80x"}) EXPECT_THROW(ParseConsoleAddress(bad, o), std::invalid_argument) << bad;
  EXPECT_TRUE(IsLoopbackHost("127.0.0.1"));
  EXPECT_TRUE(IsLoopbackHost("::1"));
  EXPECT_FALSE(IsLoopbackHost("192.168.1.4"));
  ConsoleFeed feed;
  ConsoleServer open(o, feed, nullptr);  // 0.0.0.0: a random token, never none
  EXPECT_EQ(open.token().size(), 32u);
  EXPECT_NE(open.url().find("?token=" + open.token()), std::string::npos);
}

}  // namespace
}  // namespace rigmpc
