// Hostile and absurd input against `faep serve` (issue #19), written from proto-json/PROTOCOL.md:
// one test per kind of attack, on one shared token-protected server (kinds 1-4, 9; the per-server
// kinds are in hostile_server_test.cpp). Each asserts the typed error the page documents, that the
// server process is still up, and that a fresh client's hello is answered within kFreshReplyMs.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/hostile_helpers.h"
#include "tests/integration/wire_client.h"

namespace {

using faep::testing::json;
using faep::testing::Raw;
using faep::testing::req;
using faep::testing::ServerProcess;
using faep::testing::withAttachment;
using namespace faep::testing::hostile;
namespace fs = std::filesystem;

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

// 2, per session: positions are checked against the session's reach.
TEST_F(HostileTest, Kind2PositionsOutsideTheSessionsReachAreRefused) {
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
  EXPECT_EQ(m["error"]["data"]["max"], 1e10);
  m = r->call(withAttachment(2, "frame.depth", depthParams(sid, -1e15), kDepth), 2);
  expectError(m, "invalid_params", "params.stamp");
  expectServing(*server_, "tok-en");
}

// 4, ordering and vanishing clients.
TEST_F(HostileTest, Kind4StampsMustNotGoBackAndVanishingClientsHoldNoOneUp) {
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

// 9. Output is bounded by the request: samples x duration over the cap is a typed error, never
// a line of tens of megabytes.
TEST_F(HostileTest, Kind9TrajectorySamplesAreCapped) {
  auto r = client();
  json p = createParams();
  p["planner"] = "classic";
  p["sample_rate_hz"] = 1000;
  p["exploration_box"] = {{"min", {-5, -5, 0}}, {"max", {5, 5, 3}}};
  p["camera"] = {{"width", 64}, {"height", 48}, {"fx", 38.0}, {"fy", 38.0}, {"cx", 32}, {"cy", 24}};
  p["config"] = {{"limits", {{"max_vel_mps", 0.01}, {"max_acc_mps2", 0.01}}}, {"sensing", {{"pixel_skip", 1}}}};
  const json c = create(*r, p);
  ASSERT_TRUE(c.contains("result")) << c.dump();
  const std::string sid = c["result"]["session"];
  ASSERT_TRUE(r->call(req(1, "explore.start", {{"session", sid}}), 1).contains("result"));
  ASSERT_TRUE(r->call(req(2, "odometry", {{"session", sid}, {"stamp", 0}, {"position", {0, 0, 1}}, {"yaw", 0}}), 2).contains("result"));
  // A 64 x 48 camera looking along +x at a wall 3 m away: free space before it, frontiers at the
  // edges of what it saw; at 0.01 m/s the plan lasts minutes (over 200 000 samples at 1 kHz).
  std::vector<json> before;
  json d = depthParams(sid, 0);
  d["width"] = 64;
  d["height"] = 48;
  std::string img;
  for (int i = 0; i < 64 * 48; ++i) img += std::string("\xb8\x0b", 2);  // 3000 mm
  const json m = r->call(withAttachment(3, "frame.depth", d, img), 3, &before);
  for (const json& b : before)
    if (b.value("method", "") == "trajectory") {
      EXPECT_LE(b["params"]["samples"].size(), 20000u);
    }
  expectError(m, "invalid_params", "params.sample_rate_hz");
  EXPECT_EQ(m["error"]["data"]["max_samples"], 20000);
  EXPECT_EQ(m["error"]["data"]["session"], sid);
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

// Lesser: map.get writes no predictable file in the system temporary folder.
TEST_F(HostileTest, MapGetWritesNoTemporaryFile) {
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
