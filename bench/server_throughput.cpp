// faep/1 server costs: ingest throughput of 640x480 16UC1 depth frames through the socket (decoded
// and integrated), request latency, and the same frames integrated in process for comparison.
// Run: build/bin/faep_server_bench (or `make bench`).
#include <benchmark/benchmark.h>

#include <thread>

#include "faep/client/client.h"
#include "faep/proto/messages.h"
#include "faep/server/server.h"
#include "faep/service/planning_session.h"
#include "faep/sim/depth_renderer.h"
#include "faep/sim/scene.h"

namespace {

using faep::client::json;

struct Fixture {
  faep::sim::Scene scene;
  faep::sensing::DepthImage depth;
  faep::Pose T_W_C;
  Fixture() {
    faep::sim::SceneOptions so;
    std::string why;
    faep::sim::loadScene("maze", so, &scene, &why);
    faep::sim::DepthRendererConfig rc;
    faep::sim::DepthRenderer renderer(scene.truth, rc);
    T_W_C = faep::sensing::cameraPoseFromBody(scene.start_position_W, scene.start_yaw_rad);
    depth = renderer.render(T_W_C, 1);
  }
};
Fixture& fixture() {
  static Fixture f;
  return f;
}

struct LocalServer {
  faep::server::Server server{[] {
    faep::server::ServerOptions o;
    o.port = 0;
    return o;
  }()};
  std::thread thread;
  LocalServer() {
    std::string why;
    server.start(&why);
    thread = std::thread([this] { server.run(); });
  }
  ~LocalServer() {
    server.stop();
    thread.join();
  }
};

std::string createSession(faep::client::Client& c) {
  const auto& f = fixture();
  json r;
  std::string why;
  c.callOk("session.create", {{"exploration_box", faep::proto::boxToJson(f.scene.exploration_box)}}, &r, &why);
  return r["session"];
}

json frameParams(const std::string& sid, double stamp) {
  const auto& f = fixture();
  return {{"session", sid}, {"stamp", stamp}, {"pose", faep::proto::poseToJson(f.T_W_C, true)},
          {"encoding", "16UC1"}, {"width", f.depth.width_px}, {"height", f.depth.height_px}};
}

void BM_IngestInProcess(benchmark::State& state) {
  const auto& f = fixture();
  faep::service::RunConfig run;
  faep::service::RunOptions ro;
  faep::service::PlanningSession s(faep::service::PlanningSessionConfig::FromRun(run, ro, f.scene.exploration_box));
  std::string why;
  s.init(&why);
  for (auto _ : state) benchmark::DoNotOptimize(s.integrateDepth(f.depth, f.T_W_C));
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_IngestInProcess)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_IngestThroughServer(benchmark::State& state) {
  const bool base64 = state.range(0) != 0;
  LocalServer srv;
  faep::client::Client c;
  std::string why;
  c.connect("127.0.0.1", srv.server.port(), &why);
  const std::string sid = createSession(c);
  const auto& f = fixture();
  const std::string bytes(f.depth.data.begin(), f.depth.data.end());
  const std::string b64 = faep::proto::base64Encode(bytes);
  double stamp = 0;
  for (auto _ : state) {
    json p = frameParams(sid, stamp += 0.033);
    faep::client::Message m;
    if (base64) {
      p["data"] = b64;
      c.call("frame.depth", p, &m, &why);
    } else {
      c.call("frame.depth", p, &m, &why, bytes);
    }
    if (m.isError()) state.SkipWithError("frame rejected");
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["MB_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()) * bytes.size() / 1e6,
                                                  benchmark::Counter::kIsRate);
}
BENCHMARK(BM_IngestThroughServer)->Arg(0)->Arg(1)->ArgName("base64")->Unit(benchmark::kMillisecond)->UseRealTime();

// Pipelined: the client sends frames as notifications-with-ids without waiting, then collects the
// replies (a live client's pattern); bounded by decoding + integration on the session thread.
void BM_IngestPipelined(benchmark::State& state) {
  LocalServer srv;
  faep::client::Client c;
  std::string why;
  c.connect("127.0.0.1", srv.server.port(), &why);
  const std::string sid = createSession(c);
  const auto& f = fixture();
  const std::string bytes(f.depth.data.begin(), f.depth.data.end());
  const int batch = 16;
  double stamp = 0;
  for (auto _ : state) {
    for (int i = 0; i < batch; ++i) {
      json p = frameParams(sid, stamp += 0.033);
      json msg = {{"id", "b" + std::to_string(i)}, {"method", "frame.depth"}, {"params", p}, {"attachment_bytes", bytes.size()}};
      c.sendRaw(msg.dump() + "\n" + bytes, &why);
    }
    for (int i = 0; i < batch; ++i) {
      faep::client::Message m;
      c.next(&m, &why);
    }
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * batch, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_IngestPipelined)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RequestLatency(benchmark::State& state) {
  const bool session_bound = state.range(0) != 0;
  LocalServer srv;
  faep::client::Client c;
  std::string why;
  c.connect("127.0.0.1", srv.server.port(), &why);
  const std::string sid = createSession(c);
  for (auto _ : state) {
    faep::client::Message m;
    if (session_bound) c.call("stats", {{"session", sid}}, &m, &why);  // through the session thread
    else c.call("session.list", json::object(), &m, &why);               // connection strand only
  }
}
BENCHMARK(BM_RequestLatency)->Arg(0)->Arg(1)->ArgName("session")->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
