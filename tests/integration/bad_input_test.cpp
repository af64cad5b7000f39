// Bad input against `faep serve` over loopback: malformed framing, wrong types, out-of-range values,
// oversized messages and out-of-order sequences. Every case must get its typed error (class and,
// where the request was readable, its id) and the server must keep serving: after each case the
// same connection answers a probe request, and a second connection's session keeps integrating.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/wire_client.h"

namespace {

using json = nlohmann::json;
const std::string kBin = FAEP_BIN_DIR;

using faep::testing::Raw;
using faep::testing::req;
using faep::testing::ServerProcess;
using faep::testing::withAttachment;

json cameraJson() { return {{"width", 8}, {"height", 6}, {"fx", 4.767}, {"fy", 5.196}, {"cx", 4}, {"cy", 3}}; }
json boxJson() { return {{"min", {-4, -4, 0}}, {"max", {4, 4, 2}}}; }
json createParams() { return {{"exploration_box", boxJson()}, {"camera", cameraJson()}}; }
json depthParams(const std::string& sid, double stamp) {
  return {{"session", sid}, {"stamp", stamp},
          {"pose", {{"position", {-2.8, -2.7, 1.0}}, {"orientation", {0.5, -0.5, 0.5, -0.5}}}},
          {"encoding", "16UC1"}, {"width", 8}, {"height", 6}};
}
const std::string kDepth(8 * 6 * 2, '\x10');

struct Case {
  std::string name;
  std::string bytes;  // sent as is (complete lines, attachments included)
  std::string error_class;
  json id;  // expected id of the error (null: not tied to a request)
};

class BadInputTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = new ServerProcess(
        "--max-sessions 3 --max-line-bytes 4096 --max-attachment-bytes 100000 --max-map-voxels 2000000 "
        "--max-request-rate 0");
  }
  static void TearDownTestSuite() {
    EXPECT_EQ(server_->stop(), 0) << "faep serve did not stop cleanly";
    delete server_;
  }
  std::string last_secret;  // of the last session create() made
  std::string create(Raw& r) {
    json m = r.call(req("c", "session.create", createParams()), "c");
    EXPECT_TRUE(m.contains("result")) << m.dump();
    last_secret = m.contains("result") ? m["result"].value("secret", "") : "";
    return m.contains("result") ? m["result"]["session"].get<std::string>() : "";
  }
  void runCase(Raw& r, const Case& c) {
    SCOPED_TRACE(c.name);
    ASSERT_TRUE(r.send(c.bytes));
    std::vector<json> before;
    json probe = r.call(req("probe", "session.list", json::object()), "probe", &before);
    ASSERT_TRUE(probe.contains("result")) << "the server stopped serving this connection after: " << c.name;
    bool found = false;
    for (const json& m : before) {
      if (!m.contains("error")) continue;
      EXPECT_EQ(m["error"]["class"], c.error_class) << m.dump();
      EXPECT_EQ(m["id"], c.id) << m.dump();
      EXPECT_TRUE(m["error"]["code"].is_number_integer());
      EXPECT_FALSE(m["error"]["message"].get<std::string>().empty());
      found = true;
    }
    EXPECT_TRUE(found) << "no error for " << c.name;
  }
  static inline ServerProcess* server_ = nullptr;
};

TEST_F(BadInputTest, EveryCaseGetsItsTypedErrorAndTheServerKeepsServing) {
  Raw r(server_->port());
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r.hello().contains("result"));
  Raw other(server_->port());  // another connection with a session that must be undisturbed
  ASSERT_TRUE(other.hello().contains("result"));
  const std::string osid = create(other);
  const std::string sid = create(r);
  const std::string secret = last_secret;
  ASSERT_FALSE(sid.empty());

  auto depthWith = [&](const std::function<void(json&)>& edit, const std::string& att = kDepth) {
    json p = depthParams(sid, 0.0);
    edit(p);
    return withAttachment(9, "frame.depth", p, att);
  };
  auto createWith = [&](const std::function<void(json&)>& edit) {
    json p = createParams();
    edit(p);
    return req(3, "session.create", p) + "\n";
  };
  std::string huge_att(100001, 'x');
  std::vector<Case> cases = {
      // Framing and JSON.
      {"malformed JSON", "{not json\n", "parse_error", nullptr},
      {"NaN literal", R"({"id": 1, "method": "stats", "params": {"x": NaN}})" "\n", "parse_error", nullptr},
      {"truncated object", R"({"id": 1, "method": "stats")" "\n", "parse_error", nullptr},
      {"invalid UTF-8", std::string("{\"id\": 1, \"method\": \"st\xff\xfe\"}\n"), "parse_error", nullptr},
      {"array instead of object", "[1, 2, 3]\n", "invalid_request", nullptr},
      {"string instead of object", "\"hello\"\n", "invalid_request", nullptr},
      {"number instead of object", "42\n", "invalid_request", nullptr},
      {"no method", R"({"id": 5})" "\n", "invalid_request", 5},
      {"method not a string", R"({"id": 6, "method": 17})" "\n", "invalid_request", 6},
      // Only integers and strings of at most 128 bytes are echoed (PROTOCOL.md, "Errors").
      {"id is an object", R"({"id": {"a": 1}, "method": "stats"})" "\n", "invalid_request", nullptr},
      {"id is a float", R"({"id": 1.5, "method": "stats"})" "\n", "invalid_request", nullptr},
      {"line too long", std::string(5000, 'x') + "\n", "line_too_long", nullptr},
      {"attachment too large", withAttachment(7, "frame.depth", depthParams(sid, 0.0), huge_att), "attachment_too_large", 7},
      // Methods and types.
      {"unknown method", req(8, "no.such.method", json::object()) + "\n", "method_not_found", 8},
      {"params not an object", R"({"id": 8, "method": "session.list", "params": [1]})" "\n", "invalid_params", 8},
      {"session missing", depthWith([](json& p) { p.erase("session"); }), "invalid_params", 9},
      {"session not a string", depthWith([](json& p) { p["session"] = 12; }), "invalid_params", 9},
      {"stamp missing", depthWith([](json& p) { p.erase("stamp"); }), "invalid_params", 9},
      {"stamp is a string", depthWith([](json& p) { p["stamp"] = "now"; }), "invalid_params", 9},
      {"width out of range", depthWith([](json& p) { p["width"] = -3; }), "invalid_params", 9},
      // Frames.
      {"frame size differs from camera", depthWith([](json& p) { p["width"] = 16; }), "bad_frame", 9},
      {"attachment too short", depthWith([](json&) {}, kDepth.substr(10)), "bad_frame", 9},
      {"unknown encoding", depthWith([](json& p) { p["encoding"] = "8UC1"; }), "bad_frame", 9},
      {"bad base64", req(9, "frame.depth", [&] { json p = depthParams(sid, 0); p["data"] = "!!!"; return p; }()) + "\n", "bad_frame", 9},
      {"quaternion not unit", depthWith([](json& p) { p["pose"]["orientation"] = {1.0, 0.3, 0.0, 0.0}; }), "bad_pose", 9},
      {"null coordinate", depthWith([](json& p) { p["pose"]["position"] = {0.0, nullptr, 1.0}; }), "bad_pose", 9},
      {"rotation not orthonormal",
       depthWith([](json& p) { p["pose"].erase("orientation"); p["pose"]["rotation"] = {1, 0, 0, 0, 2, 0, 0, 0, 1}; }),
       "bad_pose", 9},
      {"odometry position of 2", req(10, "odometry", {{"session", sid}, {"stamp", 0}, {"position", {1, 2}}, {"yaw", 0}}) + "\n",
       "invalid_params", 10},
      {"odometry yaw missing", req(10, "odometry", {{"session", sid}, {"stamp", 0}, {"position", {1, 2, 1}}}) + "\n",
       "invalid_params", 10},
      {"points not an array", req(11, "frame.points", {{"session", sid}, {"stamp", 0}, {"origin", {0, 0, 1}}, {"points", 3}}) + "\n",
       "invalid_params", 11},
      {"point of 2 coordinates",
       req(11, "frame.points", {{"session", sid}, {"stamp", 0}, {"origin", {0, 0, 1}}, {"points", {{1, 2}}}}) + "\n",
       "invalid_params", 11},
      {"points attachment not whole triples",
       withAttachment(11, "frame.points", {{"session", sid}, {"stamp", 0}, {"origin", {0, 0, 1}}}, std::string(13, '\0')),
       "bad_frame", 11},
      // Sessions and ranges.
      {"frame before any session", withAttachment(12, "frame.depth", depthParams("s999", 0.0), kDepth), "session_not_found", 12},
      {"another connection's session", req(12, "stats", {{"session", osid}}) + "\n", "session_not_found", 12},
      {"explore.start without session", req(12, "explore.start", {{"session", "nope"}}) + "\n", "session_not_found", 12},
      {"config unknown key", createWith([](json& p) { p["config"] = {{"map", {{"no_such_key", 1}}}}; }), "invalid_config", 3},
      {"config wrong type", createWith([](json& p) { p["config"] = {{"map", {{"resolution_m", "fine"}}}}; }), "invalid_config", 3},
      {"config not an object", createWith([](json& p) { p["config"] = 5; }), "invalid_params", 3},
      {"unknown planner", createWith([](json& p) { p["planner"] = "nope"; }), "invalid_params", 3},
      {"unknown mode", createWith([](json& p) { p["mode"] = "fast"; }), "invalid_params", 3},
      {"box max below min", createWith([](json& p) { p["exploration_box"] = {{"min", {1, 1, 1}}, {"max", {0, 2, 2}}}; }),
       "invalid_params", 3},
      {"map over the voxel limit", createWith([](json& p) { p["exploration_box"] = {{"min", {0, 0, 0}}, {"max", {40, 40, 10}}}; }),
       "invalid_params", 3},
      {"sample rate out of range", createWith([](json& p) { p["sample_rate_hz"] = 5000; }), "invalid_params", 3},
      {"negative compute time", createWith([](json& p) { p["compute_time"] = -1; }), "invalid_params", 3},
      {"bad camera", createWith([](json& p) { p["camera"]["fx"] = -1; }), "invalid_params", 3},
      {"resume unknown session", req(13, "session.resume", {{"session", "s999"}}) + "\n", "session_not_found", 13},
      {"resume own session", req(13, "session.resume", {{"session", sid}, {"secret", secret}}) + "\n", "wrong_state", 13},
      {"resume without the secret", req(13, "session.resume", {{"session", sid}}) + "\n", "session_not_found", 13},
      {"hello with another protocol", req(14, "hello", {{"protocol", "faep/9"}}) + "\n", "invalid_params", 14},
  };
  ASSERT_GE(cases.size(), 30u);
  for (const Case& c : cases) runCase(r, c);

  // After all that the session still integrates frames, and so does the other connection's.
  json ok = r.call(withAttachment("f", "frame.depth", depthParams(sid, 0.0), kDepth), "f");
  EXPECT_TRUE(ok.contains("result")) << ok.dump();
  json ok2 = other.call(withAttachment("g", "frame.depth", depthParams(osid, 0.0), kDepth), "g");
  EXPECT_TRUE(ok2.contains("result")) << ok2.dump();
}

TEST_F(BadInputTest, SessionLimitThenServesAgain) {
  Raw r(server_->port());
  ASSERT_TRUE(r.hello().contains("result"));
  std::vector<std::string> ids;
  json err;
  for (int i = 0; i < 5 && err.is_null(); ++i) {
    json m = r.call(req(i, "session.create", createParams()), i);
    if (m.contains("result")) ids.push_back(m["result"]["session"]);
    else err = m["error"];
  }
  EXPECT_EQ(err["class"], "session_limit");
  for (const auto& id : ids) EXPECT_TRUE(r.call(req("x", "session.close", {{"session", id}}), "x").contains("result"));
  EXPECT_TRUE(r.call(req("y", "session.create", createParams()), "y").contains("result"));
}

TEST_F(BadInputTest, UnrecoverableFramingClosesOnlyThatConnection) {
  Raw keep(server_->port());
  ASSERT_TRUE(keep.hello().contains("result"));
  Raw r(server_->port());
  ASSERT_TRUE(r.hello().contains("result"));
  ASSERT_TRUE(r.send(R"({"id": 1, "method": "frame.depth", "attachment_bytes": -5})" "\n"));
  json m;
  ASSERT_TRUE(r.next(&m));
  EXPECT_EQ(m["error"]["class"], "framing_error");
  EXPECT_TRUE(m["id"].is_null());
  EXPECT_FALSE(r.next(&m)) << "the connection must be closed";
  Raw s(server_->port());
  ASSERT_TRUE(s.hello().contains("result"));
  ASSERT_TRUE(s.send(R"({"id": 1, "method": "frame.depth", "attachment_bytes": "many"})" "\n"));
  ASSERT_TRUE(s.next(&m));
  EXPECT_EQ(m["error"]["class"], "framing_error");
  // A client that vanishes mid-attachment.
  {
    Raw v(server_->port());
    ASSERT_TRUE(v.hello().contains("result"));
    ASSERT_TRUE(v.send(R"({"id": 1, "method": "frame.depth", "params": {}, "attachment_bytes": 96})" "\n" + std::string(20, 'x')));
  }
  EXPECT_TRUE(keep.call(req("p", "stats", json::object()), "p").contains("result"));
}

TEST(BadInputAuth, TokenRequiredAndCheckedBeforeAnythingElse) {
  const auto dir = std::filesystem::temp_directory_path() / ("faep_bad_input_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "token") << "s3cret-token\n"; }
  ServerProcess srv("--token-file " + (dir / "token").string());
  ASSERT_GT(srv.port(), 0);
  {
    Raw r(srv.port());
    json hello;
    ASSERT_TRUE(r.next(&hello));
    EXPECT_TRUE(hello["params"]["token_required"].get<bool>());
    json m = r.call(req(1, "session.create", createParams()), 1);
    EXPECT_EQ(m["error"]["class"], "unauthorized") << "a request before hello";
    m = r.call(req(2, "hello", {{"protocol", "faep/1"}, {"token", "s3cret-tokeN"}}), 2);
    EXPECT_EQ(m["error"]["class"], "unauthorized") << "a wrong token";
    m = r.call(req(3, "hello", {{"protocol", "faep/1"}}), 3);
    EXPECT_EQ(m["error"]["class"], "unauthorized") << "no token";
    m = r.call(req(4, "hello", {{"protocol", "faep/1"}, {"token", "s3cret-token"}}), 4);
    EXPECT_TRUE(m.contains("result")) << m.dump();
    EXPECT_TRUE(r.call(req(5, "session.create", createParams()), 5).contains("result"));
  }
  EXPECT_EQ(srv.stop(), 0);
  // FAEP_TOKEN works the same way.
  ServerProcess env_srv("", "FAEP_TOKEN=from-env");
  ASSERT_GT(env_srv.port(), 0);
  Raw r(env_srv.port());
  EXPECT_EQ(r.hello("wrong")["error"]["class"], "unauthorized");
  Raw r2(env_srv.port());
  EXPECT_TRUE(r2.hello("from-env").contains("result"));
  std::filesystem::remove_all(dir);
}

TEST(BadInputAuth, RefusesNonLoopbackWithoutToken) {
  // Refused before anything is bound (tests never listen beyond 127.0.0.1).
  const std::string err = (std::filesystem::temp_directory_path() / ("faep_refuse_" + std::to_string(getpid()))).string();
  const int rc = std::system((kBin + "/faep serve --listen 0.0.0.0:0 > /dev/null 2> " + err).c_str());
  EXPECT_NE(WEXITSTATUS(rc), 0) << "must refuse a non-loopback address without a token";
  std::ifstream in(err);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("without a token"), std::string::npos) << text;
  EXPECT_NE(text.find("--insecure"), std::string::npos) << text;
  std::filesystem::remove(err);
}

TEST(BadInputLimits, ConnectionLimitRequestRateAndIdleTimeout) {
  ServerProcess srv("--max-connections 2 --max-request-rate 20 --idle-timeout-s 1");
  ASSERT_GT(srv.port(), 0);
  Raw a(srv.port()), b(srv.port());
  ASSERT_TRUE(a.hello().contains("result"));
  ASSERT_TRUE(b.hello().contains("result"));
  {
    Raw c(srv.port());
    json m;
    ASSERT_TRUE(c.next(&m));
    EXPECT_EQ(m["error"]["class"], "connection_limit") << m.dump();
    EXPECT_FALSE(c.next(&m)) << "closed after the final error";
  }
  // 60 requests at once against 20 per second: some are refused with rate_limited, by id.
  std::string burst;
  for (int i = 0; i < 60; ++i) burst += req(100 + i, "session.list", json::object()) + "\n";
  ASSERT_TRUE(a.send(burst));
  int limited = 0, answered = 0;
  json m;
  while (answered + limited < 60 && a.next(&m)) {
    if (m.contains("error") && m["error"]["class"] == "rate_limited") {
      ++limited;
      EXPECT_GE(m["id"].get<int>(), 100);
    } else if (m.contains("result")) {
      ++answered;
    }
  }
  EXPECT_GT(limited, 0);
  EXPECT_GT(answered, 0);
  // A silent connection is told `shutdown` and closed; the server goes on.
  bool shut = false;
  while (b.next(&m))
    if (m.value("method", "") == "shutdown") shut = true;
  EXPECT_TRUE(shut);
  EXPECT_TRUE(srv.alive());
  Raw d(srv.port());
  EXPECT_TRUE(d.hello().contains("result"));
}

}  // namespace
