// Hostile and absurd input against `faep serve` (issue #19), written from proto-json/PROTOCOL.md:
// one test per kind of attack. Each asserts the typed error the page documents, that the server
// process is still up, and that a fresh client's hello is answered within kFreshReplyMs.
// DISABLED_ tests state what the server's own mechanisms (outgoing budget, hello deadline,
// session secrets, per-session ranges, output cap, state-dir care, in-memory map.get) must do;
// they fail until those land (issue #19, phase 2) and are run with --gtest_also_run_disabled_tests.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/wire_client.h"

namespace {

using faep::testing::json;
using faep::testing::Raw;
using faep::testing::req;
using faep::testing::ServerProcess;
using faep::testing::withAttachment;
namespace fs = std::filesystem;

// The issue's bound on a fresh client's hello while an attack runs.
constexpr double kFreshReplyMs = 100.0;

// Connect, read the server's hello, send ours, read the reply: wall time in ms (-1: no reply).
double freshHelloMs(uint16_t port, const std::string& token = "") {
  const auto t0 = std::chrono::steady_clock::now();
  Raw r(port, 5.0);
  if (!r.ok() || !r.hello(token).contains("result")) return -1.0;
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The server is up and a fresh client is answered in time.
void expectServing(const ServerProcess& srv, const std::string& token = "") {
  EXPECT_TRUE(srv.alive()) << "faep serve died";
  const double ms = freshHelloMs(srv.port(), token);
  EXPECT_GE(ms, 0.0) << "a fresh client got no hello reply";
  EXPECT_LT(ms, kFreshReplyMs) << "a fresh client waited " << ms << " ms for its hello reply";
}

// The reply's typed error: class and data.field.
void expectError(const json& reply, const std::string& cls, const std::string& field = "") {
  ASSERT_TRUE(reply.contains("error")) << reply.dump().substr(0, 400);
  EXPECT_EQ(reply["error"]["class"], cls) << reply.dump().substr(0, 400);
  if (!field.empty()) {
    EXPECT_EQ(reply["error"]["data"].value("field", ""), field) << reply.dump().substr(0, 400);
  }
  EXPECT_FALSE(reply["error"]["message"].get<std::string>().empty());
}

std::string nested(int depth, const std::string& open, const std::string& close) {
  std::string s;
  for (int i = 0; i < depth; ++i) s += open;
  for (int i = 0; i < depth; ++i) s += close;
  return s;
}

json camera() { return {{"width", 8}, {"height", 6}, {"fx", 4.767}, {"fy", 5.196}, {"cx", 4}, {"cy", 3}}; }
json createParams() {
  return {{"exploration_box", {{"min", {-2, -2, 0}}, {"max", {2, 2, 2}}}}, {"camera", camera()}};
}
json depthParams(const std::string& sid, double stamp, const json& position = {0.0, 0.0, 1.0}) {
  return {{"session", sid}, {"stamp", stamp}, {"pose", {{"position", position}, {"orientation", {0.5, -0.5, 0.5, -0.5}}}},
          {"encoding", "16UC1"}, {"width", 8}, {"height", 6}};
}
const std::string kDepth(8 * 6 * 2, '\x10');

// A per-test scratch folder (removed at the end).
struct Scratch {
  fs::path dir;
  explicit Scratch(const std::string& name)
      : dir(fs::temp_directory_path() / ("faep_hostile_" + name + "_" + std::to_string(getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Scratch() { fs::remove_all(dir); }
};

json create(Raw& r, json params = createParams(), const std::string& id = "c") {
  return r.call(req(id, "session.create", params), id);
}

class HostileTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new Scratch("suite");
    { std::ofstream(scratch_->dir / "token") << "tok-en\n"; }
    server_ = new ServerProcess("--token-file " + (scratch_->dir / "token").string() +
                                " --max-sessions 4 --max-map-voxels 4000000 --max-request-rate 0");
  }
  static void TearDownTestSuite() {
    EXPECT_EQ(server_->stop(), 0) << "faep serve did not stop cleanly on SIGTERM";
    delete server_;
    delete scratch_;
  }
  static std::unique_ptr<Raw> client() {
    auto r = std::make_unique<Raw>(server_->port());
    EXPECT_TRUE(r->hello("tok-en").contains("result"));
    return r;
  }
  static inline ServerProcess* server_ = nullptr;
  static inline Scratch* scratch_ = nullptr;
};

// 1. Deep nesting before authentication: a parse_error (id null), nothing is echoed.
TEST_F(HostileTest, Kind1DeepNestingBeforeAuthenticationIsAParseError) {
  Raw r(server_->port());
  json m;
  ASSERT_TRUE(r.next(&m));  // the server's hello; no client hello: not authenticated
  r.send(R"({"id": )" + nested(100000, "[", "]") + R"(, "method": "hello"})" "\n");
  ASSERT_TRUE(r.next(&m));
  expectError(m, "parse_error");
  EXPECT_TRUE(m["id"].is_null());
  r.send(R"({"id": 1, "method": "hello", "params": )" + nested(150000, R"({"a":)", "}") + "}\n");
  ASSERT_TRUE(r.next(&m));
  expectError(m, "parse_error");
  EXPECT_TRUE(m["id"].is_null());
  // Ids that parse but are neither an integer nor a short string are not echoed.
  const std::vector<std::string> bad_ids = {nested(40, "[", "]"), "{\"a\": [1, 2]}", "\"" + std::string(5000, 'x') + "\"", "1.5",
                                           "true"};
  for (const std::string& id : bad_ids) {
    r.send(R"({"id": )" + id + R"(, "method": "stats"})" "\n");
    ASSERT_TRUE(r.next(&m));
    expectError(m, "invalid_request", "id");
    EXPECT_TRUE(m["id"].is_null()) << id.substr(0, 40);
  }
  expectServing(*server_, "tok-en");
}

// 2. Finite values that used to pass: ranges with typed errors naming field and range.
TEST_F(HostileTest, Kind2FiniteButAbsurdValuesGetRangeErrors) {
  auto r = client();
  const json c = create(*r);
  ASSERT_TRUE(c.contains("result")) << c.dump();
  const std::string sid = c["result"]["session"];
  json m = r->call(withAttachment(1, "frame.depth", depthParams(sid, 1.0, {2e307, 0.0, 1.0}), kDepth), 1);
  expectError(m, "invalid_params", "params.pose.position");
  EXPECT_EQ(m["error"]["data"]["max"], 2e5);
  m = r->call(req(2, "frame.points", {{"session", sid}, {"stamp", 1.0}, {"origin", {-1e308, 0, 1}}, {"points", {{0, 0, 1}}}}), 2);
  expectError(m, "invalid_params", "params.origin");
  m = r->call(req(3, "frame.points", {{"session", sid}, {"stamp", 1.0}, {"origin", {0, 0, 1}}, {"points", {{1e300, 0, 1}}}}), 3);
  expectError(m, "invalid_params", "params.points");
  json p = createParams();
  p["camera"]["fx"] = 1e-307;
  expectError(create(*r, p, "4"), "invalid_params", "params.camera.fx");
  m = r->call(req(7, "odometry", {{"session", sid}, {"stamp", 1.0}, {"position", {0, 0, 1}}, {"yaw", 0}, {"velocity", {1e308, 0, 0}}}), 7);
  expectError(m, "invalid_params", "params.velocity");
  // The session still integrates an ordinary frame.
  m = r->call(withAttachment(8, "frame.depth", depthParams(sid, 1.0), kDepth), 8);
  EXPECT_TRUE(m.contains("result")) << m.dump();
  expectServing(*server_, "tok-en");
}

// 2, per session (needs the server to check positions against the session: not yet wired).
TEST_F(HostileTest, DISABLED_Kind2PositionsOutsideTheSessionsReachAreRefused) {
  auto r = client();
  const json c = create(*r);
  ASSERT_TRUE(c.contains("result")) << c.dump();
  const std::string sid = c["result"]["session"];
  // Within +-2e5 m but outside this session's reach (map box grown by 100 m).
  json m = r->call(withAttachment(5, "frame.depth", depthParams(sid, 1.0, {5e4, 0.0, 1.0}), kDepth), 5);
  expectError(m, "invalid_params", "params.pose.position");
  m = r->call(req(6, "odometry", {{"session", sid}, {"stamp", 1.0}, {"position", {0, -3e3, 1}}, {"yaw", 0}}), 6);
  expectError(m, "invalid_params", "params.position");
  expectServing(*server_, "tok-en");
}

// 3. The issue's example of a worker that threw: the frame gets a reply (a result or a typed
// error), the session and the server go on.
TEST_F(HostileTest, Kind3SlowLimitsWithoutSamplesAnswerTheFrame) {
  auto r = client();
  json p = createParams();
  p["planner"] = "faep";
  p["sample_rate_hz"] = 0;
  p["config"] = {{"limits", {{"max_vel_mps", 0.01}}}};
  const json c = create(*r, p);
  ASSERT_TRUE(c.contains("result")) << c.dump();
  const std::string sid = c["result"]["session"];
  ASSERT_TRUE(r->call(req(1, "explore.start", {{"session", sid}}), 1).contains("result"));
  ASSERT_TRUE(r->call(req(2, "odometry", {{"session", sid}, {"stamp", 0.5}, {"position", {0, 0, 1}}, {"yaw", 0}}), 2).contains("result"));
  const json m = r->call(withAttachment(3, "frame.depth", depthParams(sid, 0.5), kDepth), 3);
  ASSERT_TRUE(m.contains("result") || m.contains("error")) << "no reply to the frame";
  if (m.contains("error")) {
    EXPECT_EQ(m["error"]["class"], "internal_error") << m.dump();
  }
  EXPECT_TRUE(r->call(req(4, "stats", {{"session", sid}}), 4).is_object());
  expectServing(*server_, "tok-en");
}

// 4. Stamps of 1e15 s and limits of 1e-308 are refused; stamps must not go back; a client that
// leaves a busy session does not hold anyone up.
TEST_F(HostileTest, Kind4AbsurdStampsAndLimitsAreRefused) {
  auto r = client();
  json p = createParams();
  p["config"] = {{"limits", {{"max_acc_mps2", 1e-308}}}};
  expectError(create(*r, p, "a"), "invalid_config", "params.config");
  p["config"] = {{"limits", {{"max_vel_mps", 1e-308}}}};
  expectError(create(*r, p, "b"), "invalid_config", "params.config");
  const json c = create(*r);
  ASSERT_TRUE(c.contains("result")) << c.dump();
  const std::string sid = c["result"]["session"];
  json m = r->call(req(1, "odometry", {{"session", sid}, {"stamp", 1e15}, {"position", {0, 0, 1}}, {"yaw", 0}}), 1);
  expectError(m, "invalid_params", "params.stamp");
  EXPECT_EQ(m["error"]["data"]["max"], 1e9);
  m = r->call(withAttachment(2, "frame.depth", depthParams(sid, -1e15), kDepth), 2);
  expectError(m, "invalid_params", "params.stamp");
  expectServing(*server_, "tok-en");
}

// 4, ordering and vanishing clients (needs the server's per-session stamp check: not yet wired).
TEST_F(HostileTest, DISABLED_Kind4StampsMustNotGoBackAndVanishingClientsHoldNoOneUp) {
  auto r = client();
  const json c = create(*r);
  ASSERT_TRUE(c.contains("result")) << c.dump();
  const std::string sid = c["result"]["session"];
  json m;
  // Ordering: a stamp earlier than the last accepted one is refused.
  ASSERT_TRUE(r->call(withAttachment(3, "frame.depth", depthParams(sid, 5.0), kDepth), 3).contains("result"));
  m = r->call(req(4, "odometry", {{"session", sid}, {"stamp", 4.0}, {"position", {0, 0, 1}}, {"yaw", 0}}), 4);
  expectError(m, "invalid_params", "params.stamp");
  EXPECT_TRUE(r->call(req(5, "odometry", {{"session", sid}, {"stamp", 5.0}, {"position", {0, 0, 1}}, {"yaw", 0}}), 5).contains("result"));
  // Two clients queue frames on exploring sessions and vanish without reading.
  for (int k = 0; k < 2; ++k) {
    auto v = client();
    const json vc = create(*v, createParams(), "v");
    ASSERT_TRUE(vc.contains("result")) << vc.dump();
    const std::string vid = vc["result"]["session"];
    std::string burst = req("s", "explore.start", {{"session", vid}}) + "\n";
    for (int i = 0; i < 50; ++i) burst += withAttachment(i, "frame.depth", depthParams(vid, 1.0 + i), kDepth);
    v->send(burst);
  }
  expectServing(*server_, "tok-en");
}

// 5. A client that sends megabytes of junk lines and never reads: the other clients are served,
// and that client is cut off with at most one `overloaded`.
TEST(HostileOverload, DISABLED_AClientThatNeverReadsIsCutOffWithOneOverloaded) {
  ServerProcess srv("--max-outgoing-bytes 65536 --max-request-rate 0");
  ASSERT_GT(srv.port(), 0);
  Raw junk(srv.port(), 20.0);
  std::atomic<bool> sent_all{false};
  std::thread sender([&] {
    const std::string chunk(64 * 1024, '\n');
    std::string lines;
    for (int i = 0; i < 32768; ++i) lines += "x\n";  // 64 KiB of bad lines
    bool ok = true;
    for (int i = 0; i < 64 && ok; ++i) ok = junk.send(lines);  // 4 MiB
    sent_all = ok;
  });
  for (int i = 0; i < 5; ++i) {
    expectServing(srv);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  sender.join();
  // Now read what the junk client got: parse errors, at most one overloaded, then the close.
  json m;
  int overloaded = 0, lines = 0;
  bool closed = false;
  for (;;) {
    if (!junk.next(&m)) {
      closed = true;
      break;
    }
    ++lines;
    if (m.contains("error") && m["error"]["class"] == "overloaded") ++overloaded;
    if (lines > 200000) break;
  }
  EXPECT_TRUE(closed) << "the connection that never read is still open";
  EXPECT_LE(overloaded, 1);
  EXPECT_FALSE(sent_all) << "4 MiB of junk were accepted from a client that never read";
  expectServing(srv);
  EXPECT_EQ(srv.stop(), 0);
}

// 6. Refused session.create requests allocate nothing and cost nothing; closing sessions with
// queued work does not stall others.
TEST(HostileSessions, DISABLED_RefusedCreatesAndBusyClosesDoNotStallOthers) {
  ServerProcess srv("--max-sessions 1 --max-request-rate 0");
  ASSERT_GT(srv.port(), 0);
  Raw a(srv.port());
  ASSERT_TRUE(a.hello().contains("result"));
  ASSERT_TRUE(create(a).contains("result"));
  // 20 creates of a 60 Mi-voxel map (about 420 MB each) while the server is full.
  Raw b(srv.port());
  ASSERT_TRUE(b.hello().contains("result"));
  json big = createParams();
  big["exploration_box"] = {{"min", {0, 0, 0}}, {"max", {78, 78, 8}}};
  std::string burst;
  for (int i = 0; i < 20; ++i) burst += req(i, "session.create", big) + "\n";
  const auto t0 = std::chrono::steady_clock::now();
  b.send(burst);
  json m;
  int refused = 0;
  while (refused < 20 && b.next(&m))
    if (m.contains("error") && m["error"]["class"] == "session_limit") ++refused;
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(refused, 20);
  EXPECT_LT(ms, 20 * kFreshReplyMs) << "20 refused creates took " << ms << " ms";
  expectServing(srv);
  // Sessions with 60 queued frames each, closed at once (and one connection dropped).
  ServerProcess srv2("--max-sessions 4 --max-request-rate 0");
  for (int k = 0; k < 3; ++k) {
    Raw c(srv2.port());
    ASSERT_TRUE(c.hello().contains("result"));
    const json cc = create(c);
    ASSERT_TRUE(cc.contains("result"));
    const std::string sid = cc["result"]["session"];
    std::string frames = req("s", "explore.start", {{"session", sid}}) + "\n";
    for (int i = 0; i < 60; ++i) frames += withAttachment(i, "frame.depth", depthParams(sid, 1.0 + i), kDepth);
    c.send(frames + req("x", "session.close", {{"session", sid}}) + "\n");
    expectServing(srv2);
  }
  expectServing(srv2);
  EXPECT_EQ(srv.stop(), 0);
  EXPECT_EQ(srv2.stop(), 0);
}

// 7. Connections that never authenticate cannot hold every slot: a hello deadline and a quota of
// unauthenticated connections; blank lines do not keep them alive.
TEST(HostileConnections, DISABLED_UnauthenticatedConnectionsCannotLockOutTheTokenHolder) {
  Scratch s("auth");
  { std::ofstream(s.dir / "token") << "tok-en\n"; }
  ServerProcess srv("--token-file " + (s.dir / "token").string() + " --max-connections 4 --hello-timeout-s 1");
  ASSERT_GT(srv.port(), 0);
  std::vector<std::unique_ptr<Raw>> idle;
  for (int i = 0; i < 6; ++i) idle.push_back(std::make_unique<Raw>(srv.port(), 5.0));
  // The token holder gets in at once although six sockets sit there.
  expectServing(srv, "tok-en");
  // Blank lines every 100 ms for 2 s: the hello deadline (1 s) closes them all anyway.
  for (int t = 0; t < 20; ++t) {
    for (auto& r : idle) r->send("\n");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (auto& r : idle) {
    json m;
    bool closed = false;
    for (int n = 0; n < 10; ++n)
      if (!r->next(&m)) {
        closed = true;
        break;
      }
    EXPECT_TRUE(closed) << "an unauthenticated connection outlived the hello deadline";
  }
  expectServing(srv, "tok-en");
  EXPECT_EQ(srv.stop(), 0);
}

// 8. Session ids are unguessable and resuming needs the session's secret; nothing is revealed
// about other connections' sessions.
TEST(HostileResume, SessionsCannotBeTakenOverById) {
  Scratch s("resume");
  ServerProcess srv("--state-dir " + (s.dir / "state").string() + " --max-request-rate 0");
  ASSERT_GT(srv.port(), 0);
  std::string sid, secret;
  {
    Raw owner(srv.port());
    ASSERT_TRUE(owner.hello().contains("result"));
    const json c = create(owner);
    ASSERT_TRUE(c.contains("result")) << c.dump();
    sid = c["result"]["session"];
    ASSERT_TRUE(c["result"]["secret"].is_string()) << c.dump();
    secret = c["result"]["secret"];
    EXPECT_GE(sid.size(), 32u) << "session ids must carry 128 random bits: " << sid;
    EXPECT_GE(secret.size(), 32u);
    const json c2 = create(owner, createParams(), "c2");
    ASSERT_TRUE(c2.contains("result"));
    EXPECT_NE(c2["result"]["session"], sid);
    // Another connection sees nothing of them while the owner is connected.
    Raw other(srv.port());
    ASSERT_TRUE(other.hello().contains("result"));
    const json l = other.call(req(1, "session.list", json::object()), 1);
    EXPECT_TRUE(l["result"]["sessions"].empty()) << l.dump();
    const json probe = other.call(req(2, "session.resume", {{"session", sid}}), 2);
    const json unknown = other.call(req(3, "session.resume", {{"session", std::string(32, 'f')}}), 3);
    expectError(probe, "session_not_found");
    expectError(unknown, "session_not_found");
    EXPECT_EQ(probe["error"]["message"].get<std::string>().find(sid) == std::string::npos,
              unknown["error"]["message"].get<std::string>().find(std::string(32, 'f')) == std::string::npos);
  }  // the owner's connection drops: its sessions are detached
  Raw thief(srv.port());
  ASSERT_TRUE(thief.hello().contains("result"));
  expectError(thief.call(req(1, "session.resume", {{"session", sid}}), 1), "session_not_found");
  expectError(thief.call(req(2, "session.resume", {{"session", sid}, {"secret", "0123"}}), 2), "session_not_found");
  expectError(thief.call(req(3, "map.get", {{"session", sid}}), 3), "session_not_found");
  Raw back(srv.port());
  ASSERT_TRUE(back.hello().contains("result"));
  const json res = back.call(req(4, "session.resume", {{"session", sid}, {"secret", secret}}), 4);
  ASSERT_TRUE(res.contains("result")) << res.dump();
  EXPECT_TRUE(res["result"]["resumed"].get<bool>());
  expectServing(srv);
  EXPECT_EQ(srv.stop(), 0);
}

// 9. Output is bounded by the request: samples x duration over the cap is a typed error, never
// a line of tens of megabytes.
TEST_F(HostileTest, DISABLED_Kind9TrajectorySamplesAreCapped) {
  auto r = client();
  json p = createParams();
  p["planner"] = "classic";
  p["sample_rate_hz"] = 1000;
  p["config"] = {{"limits", {{"max_vel_mps", 0.01}, {"max_acc_mps2", 0.01}}}};
  const json c = create(*r, p);
  ASSERT_TRUE(c.contains("result")) << c.dump();
  const std::string sid = c["result"]["session"];
  ASSERT_TRUE(r->call(req(1, "explore.start", {{"session", sid}}), 1).contains("result"));
  ASSERT_TRUE(r->call(req(2, "odometry", {{"session", sid}, {"stamp", 0}, {"position", {0, 0, 1}}, {"yaw", 0}}), 2).contains("result"));
  // A wall of points at x = 1.5 m: free space before it, frontiers at its edges.
  json pts = json::array();
  for (double y = -1.0; y <= 1.0; y += 0.1)
    for (double z = 0.5; z <= 1.5; z += 0.1) pts.push_back({1.5, y, z});
  std::vector<json> before;
  const json m = r->call(req(3, "frame.points", {{"session", sid}, {"stamp", 0}, {"origin", {0, 0, 1}}, {"points", pts}}), 3, &before);
  for (const json& b : before)
    if (b.value("method", "") == "trajectory") {
      EXPECT_LE(b["params"]["samples"].size(), 20000u);
    }
  expectError(m, "invalid_params", "params.sample_rate_hz");
  EXPECT_EQ(m["error"]["data"]["max_samples"], 20000);
  expectServing(*server_, "tok-en");
}

// Lesser: 64-bit integers are checked before narrowing.
TEST_F(HostileTest, IntegersAreNotNarrowedBeforeTheRangeCheck) {
  auto r = client();
  json p = createParams();
  p["config"] = {{"sensing", {{"pixel_skip", 4294967298ull}}}};
  const json m = create(*r, p);
  expectError(m, "invalid_config", "params.config");
  EXPECT_NE(m["error"]["message"].get<std::string>().find("sensing.pixel_skip"), std::string::npos) << m.dump();
  json w = depthParams("x", 0);
  w["width"] = 18446744073709551615ull;
  expectError(r->call(withAttachment(9, "frame.depth", w, kDepth), 9), "session_not_found");
  expectServing(*server_, "tok-en");
}

// Lesser: --token-file uses its first line (as --help says).
TEST(HostileLesser, TokenFileUsesItsFirstLine) {
  Scratch s("token");
  { std::ofstream(s.dir / "token") << "first-line\nsecond line\n"; }
  ServerProcess srv("--token-file " + (s.dir / "token").string());
  ASSERT_GT(srv.port(), 0);
  Raw r(srv.port());
  EXPECT_TRUE(r.hello("first-line").contains("result"));
  expectServing(srv, "first-line");
  EXPECT_EQ(srv.stop(), 0);
}

// Lesser: start-up with --state-dir deletes no foreign *.tmp file and keeps both of two
// snapshots of the same session.
TEST(HostileLesser, DISABLED_StateDirStartUpDeletesNothingItDidNotWrite) {
  Scratch s("state");
  const fs::path state = s.dir / "state";
  {
    ServerProcess srv("--state-dir " + state.string());
    ASSERT_GT(srv.port(), 0);
    Raw r(srv.port());
    ASSERT_TRUE(r.hello().contains("result"));
    const json c = create(r);
    ASSERT_TRUE(c.contains("result"));
    ASSERT_TRUE(r.call(withAttachment(1, "frame.depth", depthParams(c["result"]["session"], 1.0), kDepth), 1).contains("result"));
    EXPECT_EQ(srv.stop(), 0);  // graceful: the snapshot is written
  }
  std::vector<fs::path> snaps;
  for (const auto& e : fs::directory_iterator(state))
    if (e.path().extension() == ".snap") snaps.push_back(e.path());
  ASSERT_EQ(snaps.size(), 1u);
  fs::copy_file(snaps[0], state / "session-copy.snap");
  { std::ofstream(state / "notes.tmp") << "someone else's file\n"; }
  ServerProcess srv("--state-dir " + state.string());
  ASSERT_GT(srv.port(), 0);
  expectServing(srv);
  EXPECT_EQ(srv.stop(), 0);
  EXPECT_TRUE(fs::exists(state / "notes.tmp"));
  EXPECT_TRUE(fs::exists(snaps[0]));
  EXPECT_TRUE(fs::exists(state / "session-copy.snap"));
}

// Lesser: map.get writes no predictable file in the system temporary folder.
TEST_F(HostileTest, DISABLED_MapGetWritesNoTemporaryFile) {
  auto count = [] {
    int n = 0;
    for (const auto& e : fs::directory_iterator(fs::temp_directory_path()))
      if (e.path().filename().string().rfind("faep-map-", 0) == 0) ++n;
    return n;
  };
  auto r = client();
  const json c = create(*r);
  ASSERT_TRUE(c.contains("result"));
  const std::string sid = c["result"]["session"];
  const int before = count();
  for (int i = 0; i < 20; ++i) {
    const json m = r->call(req(i, "map.get", {{"session", sid}, {"encoding", "base64"}}), i);
    ASSERT_TRUE(m.contains("result")) << m.dump();
    EXPECT_EQ(count(), before);
  }
  expectServing(*server_, "tok-en");
}

}  // namespace
