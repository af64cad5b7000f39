// faep/1.1 from PROTOCOL.md and schemas/v1 alone, against a `faep serve` on loopback: version
// negotiation (faep/1 clients keep working), strict params, ping, trajectory.current, stamp order,
// frames before odometry, errors of notifications, camera errors, the default planner, zstd frames.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "faep/proto/depth_codec.h"
#include "tests/integration/wire_client.h"

namespace {

using faep::testing::json;
using faep::testing::Raw;
using faep::testing::ServerProcess;

class Protocol11 : public ::testing::Test {
 protected:
  // One connection opens up to 6 sessions (DefaultPlannerIsFaep): over the default quota of 4.
  static void SetUpTestSuite() { server_ = new ServerProcess("--max-sessions 8 --max-sessions-per-connection 8"); }
  static void TearDownTestSuite() {
    EXPECT_EQ(server_->stop(), 0);
    delete server_;
  }
  // A connection past hello (protocol as given; "" sends none).
  std::unique_ptr<Raw> connect(const std::string& protocol = "faep/1.1", json* greeting = nullptr, json* reply = nullptr) {
    auto r = std::make_unique<Raw>(server_->port(), 60.0);
    json g;
    EXPECT_TRUE(r->next(&g));
    if (greeting) *greeting = g;
    json p = {{"client", "protocol11-test"}};
    if (!protocol.empty()) p["protocol"] = protocol;
    const json h = r->call(json{{"id", 0}, {"method", "hello"}, {"params", p}}.dump(), 0);
    if (reply) *reply = h;
    return r;
  }
  json call(Raw& r, const std::string& method, const json& params, std::vector<json>* before = nullptr,
            const std::string& attachment = "") {
    json msg = {{"id", ++id_}, {"method", method}, {"params", params}};
    if (!attachment.empty()) msg["attachment_bytes"] = attachment.size();
    if (!attachment.empty()) {
      EXPECT_TRUE(r.send(msg.dump() + "\n" + attachment));
      json m;
      while (r.next(&m)) {
        if (m.contains("id") && m["id"] == id_) return m;
        if (before) before->push_back(m);
      }
      return json();
    }
    return r.call(msg.dump(), id_, before);
  }
  static json box() { return {{"min", {-4, -4, 0}}, {"max", {4, 4, 2}}}; }
  static json smallCamera() { return {{"width", 8}, {"height", 6}, {"fx", 4.767}, {"fy", 5.196}, {"cx", 4}, {"cy", 3}}; }
  std::string session(Raw& r, json extra = json::object()) {
    extra["exploration_box"] = box();
    extra["camera"] = smallCamera();
    const json m = call(r, "session.create", extra);
    EXPECT_TRUE(m.contains("result")) << m.dump();
    return m.contains("result") ? m["result"]["session"].get<std::string>() : "";
  }
  static json depth(const std::string& sid, double stamp, const std::string& enc = "16UC1") {
    return {{"session", sid}, {"stamp", stamp},
            {"pose", {{"position", {-2.8, -2.7, 1.0}}, {"orientation", {0.5, -0.5, 0.5, -0.5}}}},
            {"encoding", enc}, {"width", 8}, {"height", 6}};
  }
  static json odom(const std::string& sid, double stamp) {
    return {{"session", sid}, {"stamp", stamp}, {"position", {-2.8, -2.7, 1.0}}, {"yaw", 0.0}};
  }
  static std::string frameBytes() {  // 8 x 6 16UC1, 2 m everywhere
    std::string b(8 * 6 * 2, '\0');
    for (size_t i = 0; i < b.size(); i += 2) b[i] = static_cast<char>(2000 & 0xff), b[i + 1] = static_cast<char>(2000 >> 8);
    return b;
  }
  static json errorOf(const json& m) { return m.contains("error") ? m["error"] : json(); }
  static inline ServerProcess* server_ = nullptr;
  int id_ = 0;
};

TEST_F(Protocol11, GreetingNamesBothVersionsAndTheReplyTheAgreedOne) {
  json greeting, reply;
  connect("faep/1.1", &greeting, &reply);
  EXPECT_EQ(greeting["params"]["protocol"], "faep/1.1");
  EXPECT_EQ(greeting["params"]["protocols"], json({"faep/1.1", "faep/1"}));
  EXPECT_EQ(reply["result"]["protocol"], "faep/1.1");
  connect("", nullptr, &reply);
  EXPECT_EQ(reply["result"]["protocol"], "faep/1.1");
  connect("faep/2", nullptr, &reply);
  EXPECT_EQ(errorOf(reply)["class"], "invalid_params");
  EXPECT_EQ(errorOf(reply)["data"]["field"], "params.protocol");
}

TEST_F(Protocol11, AFaep1ClientFliesALockstepSession) {
  json reply;
  auto r = connect("faep/1", nullptr, &reply);
  EXPECT_EQ(reply["result"]["protocol"], "faep/1");
  const std::string sid = session(*r, {{"planner", "classic"}});
  EXPECT_TRUE(call(*r, "explore.start", {{"session", sid}}).contains("result"));
  EXPECT_TRUE(call(*r, "odometry", odom(sid, 0.0)).contains("result"));
  const json f = call(*r, "frame.depth", depth(sid, 0.0), nullptr, frameBytes());
  ASSERT_TRUE(f.contains("result")) << f.dump();
  EXPECT_FALSE(f["result"]["plan"].is_null());
}

TEST_F(Protocol11, UnknownFieldsAreInvalidParamsNamingThem) {
  auto r = connect();
  json m = call(*r, "session.create", {{"exploration_box", box()}, {"sample_rate", 5}});
  EXPECT_EQ(errorOf(m)["class"], "invalid_params");
  EXPECT_EQ(errorOf(m)["data"]["field"], "params.sample_rate");
  m = call(*r, "session.create", {{"exploration_box", box()}, {"camera", {{"width", 8}, {"height", 6}, {"fx", 4}, {"fy", 4}, {"cx", 4}, {"cy", 3}, {"k1", 0}}}});
  EXPECT_EQ(errorOf(m)["data"]["field"], "params.camera.k1");
  const std::string sid = session(*r);
  json o = odom(sid, 0.0);
  o["yawrate"] = 0.1;
  m = call(*r, "odometry", o);
  EXPECT_EQ(errorOf(m)["class"], "invalid_params");
  EXPECT_EQ(errorOf(m)["data"]["field"], "params.yawrate");
  json d = depth(sid, 0.0);
  d["pose"]["quaternion"] = {1, 0, 0, 0};
  m = call(*r, "frame.depth", d);
  EXPECT_EQ(errorOf(m)["data"]["field"], "params.pose.quaternion");
  m = call(*r, "stats", {{"session", sid}, {"verbose", true}});
  EXPECT_EQ(errorOf(m)["data"]["field"], "params.verbose");
}

TEST_F(Protocol11, PingAnswersPong) {
  auto r = connect();
  EXPECT_EQ(call(*r, "ping", json::object())["result"]["pong"], true);
}

TEST_F(Protocol11, DefaultPlannerIsFaep) {
  auto r = connect();
  const json m = call(*r, "session.create", {{"exploration_box", box()}});
  EXPECT_EQ(m["result"]["planner"], "faep");
  for (const char* p : {"faep", "fuel", "classic", "nbvp", "aeplanner"})
    EXPECT_TRUE(call(*r, "session.create", {{"exploration_box", box()}, {"planner", p}}).contains("result")) << p;
}

TEST_F(Protocol11, StampsMustNotGoBackwards) {
  auto r = connect();
  const std::string sid = session(*r);
  EXPECT_TRUE(call(*r, "odometry", odom(sid, 3.2)).contains("result"));
  EXPECT_TRUE(call(*r, "odometry", odom(sid, 3.2)).contains("result"));  // equal is fine
  json m = call(*r, "frame.depth", depth(sid, 3.1), nullptr, frameBytes());
  EXPECT_EQ(errorOf(m)["class"], "invalid_params");
  EXPECT_EQ(errorOf(m)["data"]["field"], "params.stamp");
  EXPECT_EQ(errorOf(m)["data"]["min"], 3.2);
  // Negative stamps are fine in a fresh session.
  const std::string s2 = session(*r);
  EXPECT_TRUE(call(*r, "odometry", odom(s2, -5.0)).contains("result"));
}

TEST_F(Protocol11, ErrorsOfNotificationsNameMethodAndStamp) {
  auto r = connect();
  const std::string sid = session(*r);
  EXPECT_TRUE(call(*r, "odometry", odom(sid, 3.2)).contains("result"));
  ASSERT_TRUE(r->send(json{{"method", "odometry"}, {"params", odom(sid, 2.0)}}.dump() + "\n"));
  json m;
  ASSERT_TRUE(r->next(&m));
  EXPECT_TRUE(m["id"].is_null());
  EXPECT_EQ(m["error"]["class"], "invalid_params");
  EXPECT_EQ(m["error"]["data"]["method"], "odometry");
  EXPECT_EQ(m["error"]["data"]["stamp"], 2.0);
}

TEST_F(Protocol11, NoPlanBeforeTheFirstOdometry) {
  auto r = connect();
  const std::string sid = session(*r, {{"planner", "classic"}});
  EXPECT_TRUE(call(*r, "explore.start", {{"session", sid}}).contains("result"));
  json f = call(*r, "frame.depth", depth(sid, 0.0), nullptr, frameBytes());
  ASSERT_TRUE(f.contains("result")) << f.dump();
  EXPECT_TRUE(f["result"]["plan"].is_null());
  EXPECT_GT(f["result"]["explored_volume_m3"].get<double>(), 0.0);  // integrated all the same
  EXPECT_TRUE(call(*r, "odometry", odom(sid, 0.1)).contains("result"));
  f = call(*r, "frame.depth", depth(sid, 0.1), nullptr, frameBytes());
  EXPECT_FALSE(f["result"]["plan"].is_null());
}

TEST_F(Protocol11, TrajectoryCurrentIsTheNewestTrajectorySent) {
  auto r = connect();
  // An 80 x 60 camera seeing nothing within range: free space up to 4.5 m, frontiers at its edge.
  const json c = call(*r, "session.create",
                      {{"exploration_box", box()}, {"planner", "classic"},
                       {"camera", {{"width", 80}, {"height", 60}, {"fx", 47.67}, {"fy", 51.96}, {"cx", 40}, {"cy", 30}}}});
  const std::string sid = c["result"]["session"];
  auto frame = [&](double stamp, std::vector<json>* before) {
    json d = depth(sid, stamp);
    d["width"] = 80;
    d["height"] = 60;
    return call(*r, "frame.depth", d, before, std::string(80 * 60 * 2, '\0'));
  };
  EXPECT_TRUE(call(*r, "trajectory.current", {{"session", sid}})["result"]["trajectory"].is_null());
  EXPECT_TRUE(call(*r, "explore.start", {{"session", sid}}).contains("result"));
  json sent, f;
  for (int i = 0; i < 40 && sent.is_null(); ++i) {  // frames until a plan succeeds (bounded)
    EXPECT_TRUE(call(*r, "odometry", odom(sid, 0.1 * i)).contains("result"));
    std::vector<json> before;
    f = frame(0.1 * i, &before);
    for (const auto& n : before)
      if (n.value("method", "") == "trajectory") sent = n["params"];
  }
  ASSERT_FALSE(sent.is_null()) << f.dump();
  const json cur = call(*r, "trajectory.current", {{"session", sid}});
  EXPECT_EQ(cur["result"]["trajectory"], sent);
  EXPECT_EQ(cur["result"]["trajectory"]["id"], f["result"]["plan"]["trajectory_id"]);
}

TEST_F(Protocol11, CameraErrorsNameTheRequestFields) {
  auto r = connect();
  const json m = call(*r, "session.create",
                      {{"exploration_box", box()}, {"camera", {{"width", 8}, {"height", 6}, {"fx", 4}, {"fy", 4}, {"cx", 9}, {"cy", 3}}}});
  EXPECT_EQ(errorOf(m)["class"], "invalid_params");
  EXPECT_EQ(errorOf(m)["data"]["field"], "params.camera.cx");
  EXPECT_EQ(errorOf(m)["message"].get<std::string>().find("cx_px"), std::string::npos);
}

TEST_F(Protocol11, OversizedExplorationBoxIsInvalidParamsOnTheBox) {
  auto r = connect();
  const json m = call(*r, "session.create", {{"exploration_box", {{"min", {-500, -500, 0}}, {"max", {500, 500, 10}}}}});
  EXPECT_EQ(errorOf(m)["class"], "invalid_params");
  EXPECT_EQ(errorOf(m)["data"]["field"], "params.exploration_box");
}

TEST_F(Protocol11, ZstdFramesMapAsTheRawFrame) {
  auto r = connect();
  json greeting;
  connect("faep/1.1", &greeting);
  const auto caps = greeting["params"]["capabilities"];
  EXPECT_NE(std::find(caps.begin(), caps.end(), "frame.depth:16UC1+zstd"), caps.end());
  const std::string raw = frameBytes();
  faep::sensing::DepthImage img;  // the same bytes as one zstd frame
  img.encoding = faep::sensing::DepthEncoding::k16UC1;
  img.width_px = 8;
  img.height_px = 6;
  img.data.assign(raw.begin(), raw.end());
  const std::string z = faep::proto::compressDepth(img);
  EXPECT_EQ(z.substr(0, 4), std::string("\x28\xb5\x2f\xfd", 4));  // the zstd frame magic
  const std::string a = session(*r), b = session(*r);
  const json fa = call(*r, "frame.depth", depth(a, 0.0), nullptr, raw);
  const json fb = call(*r, "frame.depth", depth(b, 0.0, "16UC1+zstd"), nullptr, z);
  ASSERT_TRUE(fb.contains("result")) << fb.dump();
  EXPECT_EQ(fa["result"]["explored_volume_m3"], fb["result"]["explored_volume_m3"]);
  EXPECT_EQ(fa["result"]["rays_cast"], fb["result"]["rays_cast"]);
  const json bad = call(*r, "frame.depth", depth(b, 0.1, "16UC1+zstd"), nullptr, raw);  // not a zstd frame
  EXPECT_EQ(errorOf(bad)["class"], "bad_frame");
}

}  // namespace

namespace {

TEST_F(Protocol11, ResumeWithTheSecretTakesASessionOverFromAHalfOpenConnection) {
  auto old_conn = connect();
  const json c = call(*old_conn, "session.create", {{"exploration_box", box()}, {"camera", smallCamera()}});
  const std::string sid = c["result"]["session"], secret = c["result"]["secret"];
  EXPECT_TRUE(call(*old_conn, "odometry", odom(sid, 1.0)).contains("result"));
  // The old connection stays open (half-open from the client's side); a new one resumes.
  auto fresh = connect();
  const json r = call(*fresh, "session.resume", {{"session", sid}, {"secret", secret}});
  ASSERT_TRUE(r.contains("result")) << r.dump();
  EXPECT_EQ(r["result"]["resumed"], true);
  // The page: the reply carries `frame` as session.create's does.
  ASSERT_TRUE(c["result"].contains("frame")) << c.dump();
  EXPECT_EQ(r["result"]["frame"], c["result"]["frame"]) << r.dump();
  EXPECT_TRUE(call(*fresh, "odometry", odom(sid, 1.1)).contains("result"));
  // The old connection no longer owns it (it forgets the session on its own thread: bounded wait).
  json stale;
  for (int i = 0; i < 50; ++i) {
    stale = call(*old_conn, "stats", {{"session", sid}});
    if (errorOf(stale)["class"] == "session_not_found") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(errorOf(stale)["class"], "session_not_found");
  // A wrong secret takes nothing over.
  auto third = connect();
  EXPECT_EQ(errorOf(call(*third, "session.resume", {{"session", sid}, {"secret", "00"}}))["class"], "session_not_found");
  // Closing the old connection does not close the session it lost.
  old_conn->closeNow();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_TRUE(call(*fresh, "stats", {{"session", sid}}).contains("result"));
}

// odometry.trajectory_received (PROTOCOL.md, "odometry" and "Ranges"): its form is checked in
// every session; ids must be integers >= 1, stamps in the stamp range, no other fields.
TEST_F(Protocol11, TrajectoryReceivedIsChecked) {
  auto r = connect();
  const std::string sid = session(*r);
  auto refused = [&](const json& tr) {
    json o = odom(sid, 1.0);
    o["trajectory_received"] = tr;
    return errorOf(call(*r, "odometry", o));
  };
  const std::string huge = "18446744073709551616";  // 2^64
  for (const json& bad : {json{{"id", 0}, {"stamp", 1.0}}, json{{"id", -3}, {"stamp", 1.0}},
                          json{{"id", 1.5}, {"stamp", 1.0}}, json::parse("{\"id\": " + huge + ", \"stamp\": 1}"),
                          json{{"id", "3"}, {"stamp", 1.0}}, json{{"stamp", 1.0}}}) {
    const json e = refused(bad);
    EXPECT_EQ(e["class"], "invalid_params") << bad.dump();
    EXPECT_EQ(e["data"]["field"], "params.trajectory_received.id") << bad.dump() << " -> " << e.dump();
  }
  for (const json& bad : {json{{"id", 1}, {"stamp", 1e308}}, json{{"id", 1}, {"stamp", nullptr}}, json{{"id", 1}}}) {
    const json e = refused(bad);
    EXPECT_EQ(e["class"], "invalid_params") << bad.dump();
    EXPECT_EQ(e["data"]["field"], "params.trajectory_received.stamp") << bad.dump() << " -> " << e.dump();
  }
  EXPECT_EQ(refused(json{{"id", 1}, {"stamp", 1.0}, {"late", true}})["data"]["field"], "params.trajectory_received.late");
  EXPECT_EQ(refused(json::array({1, 1.0}))["data"]["field"], "params.trajectory_received");
  // Lockstep sessions ignore a well-formed report.
  json o = odom(sid, 1.0);
  o["trajectory_received"] = {{"id", 7}, {"stamp", 1.0}};
  EXPECT_TRUE(call(*r, "odometry", o).contains("result"));
}

// A live vehicle that reports reading a trajectory late raises the session's delivery time: the
// next trajectories activate that much later than the live clock when they were planned.
TEST_F(Protocol11, LiveDeliveryTimeFollowsTheVehiclesReports) {
  auto r = connect();
  const json c = call(*r, "session.create",
                      {{"exploration_box", box()}, {"planner", "classic"}, {"mode", "live"},
                       {"camera", {{"width", 80}, {"height", 60}, {"fx", 47.67}, {"fy", 51.96}, {"cx", 40}, {"cy", 30}}}});
  ASSERT_TRUE(c.contains("result")) << c.dump();
  const std::string sid = c["result"]["session"];
  const std::string empty(80 * 60 * 2, '\0');  // nothing within range: free space to 4.5 m
  auto frame = [&](double stamp, std::vector<json>* seen) {
    json d = depth(sid, stamp);
    d["width"] = 80;
    d["height"] = 60;
    return call(*r, "frame.depth", d, seen, empty);
  };
  auto trajectories = [](const std::vector<json>& seen) {
    std::vector<json> out;
    for (const auto& n : seen)
      if (n.value("method", "") == "trajectory") out.push_back(n["params"]);
    return out;
  };
  EXPECT_TRUE(call(*r, "explore.start", {{"session", sid}}).contains("result"));
  std::vector<json> seen;
  double stamp = 0.0;
  for (int i = 0; i < 300 && trajectories(seen).empty(); ++i, stamp += 0.033) {
    EXPECT_TRUE(call(*r, "odometry", odom(sid, stamp), &seen).contains("result"));
    frame(stamp, &seen);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_FALSE(trajectories(seen).empty()) << "no trajectory in 300 frames";
  const json first = trajectories(seen).front();
  const int64_t tid = first["id"];
  json o = odom(sid, stamp);
  o["trajectory_received"] = {{"id", tid + 100}, {"stamp", stamp}};
  EXPECT_EQ(errorOf(call(*r, "odometry", o))["data"]["field"], "params.trajectory_received.id") << "an id never sent";
  // Read 1 s after its activation: lag >= 1.05 s, so 3 x lag is over the 2 s cap. The vehicle is
  // put where the trajectory ends (a vehicle left behind would make every later plan from hover
  // late: the odometry is not where the trajectory held it).
  o["trajectory_received"] = {{"id", tid}, {"stamp", first["activation_stamp"].get<double>() + 1.0}};
  o["position"] = first["samples"].back()["p"];
  o["yaw"] = first["samples"].back()["yaw"];
  const double frozen = stamp;  // from here on no odometry: the live clock runs on from it
  EXPECT_TRUE(call(*r, "odometry", o, &seen).contains("result"));
  const auto reported = std::chrono::steady_clock::now();  // before the last odometry is sent
  EXPECT_TRUE(call(*r, "odometry", o, &seen).contains("result"));  // a repeat counts once
  const json st = call(*r, "stats", {{"session", sid}}, &seen);
  ASSERT_TRUE(st.contains("result")) << st.dump();
  const json d = st["result"]["delivery"];
  EXPECT_EQ(d["reports"], 1) << d.dump();
  EXPECT_EQ(d["late_arrivals"], 1) << d.dump();
  EXPECT_GE(d["lag_max_s"].get<double>(), 1.0) << d.dump();
  EXPECT_DOUBLE_EQ(d["delivery_s"].get<double>(), 2.0) << d.dump();
  // Frames only (stamp held): the live clock is frozen + the wall time since the last odometry,
  // at most the wall time this client has waited since sending it. A trajectory planned from now
  // on activates >= 2 s after its plan was ready; 0.1 s (sim.live_delivery_s) without the report.
  const size_t before = trajectories(seen).size();
  std::vector<json> later;
  for (int i = 0; i < 1500 && later.empty(); ++i) {
    std::vector<json> got;
    frame(frozen, &got);
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - reported).count();
    for (json t : trajectories(got)) {
      t["lead_s"] = t["activation_stamp"].get<double>() - (frozen + waited);
      later.push_back(t);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_FALSE(later.empty()) << "no trajectory after the report (" << before << " before it)";
  // Transport both ways on a loaded host is allowed up to 1 s of the 2 s.
  EXPECT_GE(later.front()["lead_s"].get<double>(), 1.0) << later.front()["activation_stamp"];
  EXPECT_TRUE(call(*r, "session.close", {{"session", sid}}).contains("result"));
}

TEST(Protocol11Detached, SessionListShowsDetachedSessionsByTheirSecret) {
  const std::string dir = "/tmp/faep_protocol11_state_" + std::to_string(getpid());
  ServerProcess server("--state-dir " + dir);
  std::string sid, secret;
  {
    Raw a(server.port(), 30.0);
    ASSERT_FALSE(a.hello().is_null());
    const json c = a.call(json{{"id", 1}, {"method", "session.create"},
                               {"params", {{"exploration_box", {{"min", {-4, -4, 0}}, {"max", {4, 4, 2}}}}}}}.dump(), 1);
    sid = c["result"]["session"];
    secret = c["result"]["secret"];
    a.closeNow();  // vanishes: the session is detached
  }
  Raw b(server.port(), 30.0);
  ASSERT_FALSE(b.hello().is_null());
  json listed;
  for (int i = 0; i < 50; ++i) {  // the server notices the closed socket on its own thread
    listed = b.call(json{{"id", 2 + i}, {"method", "session.list"}, {"params", {{"secrets", {secret}}}}}.dump(), 2 + i);
    if (!listed["result"]["detached"].empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(listed["result"]["detached"].size(), 1u) << listed.dump();
  EXPECT_EQ(listed["result"]["detached"][0]["session"], sid);
  const json none = b.call(json{{"id", 100}, {"method", "session.list"}, {"params", json::object()}}.dump(), 100);
  EXPECT_TRUE(none["result"]["detached"].empty());
  const json wrong = b.call(json{{"id", 101}, {"method", "session.list"}, {"params", {{"secrets", {"ff"}}}}}.dump(), 101);
  EXPECT_TRUE(wrong["result"]["detached"].empty());
  EXPECT_EQ(server.stop(), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
