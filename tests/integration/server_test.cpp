// faep serve over loopback: bad input gets typed errors while other sessions keep working,
// sim-vehicle equals faep explore (lockstep), the committed recording replays, live sessions fuse
// every frame while they plan, and every message the server sent validates against the schemas.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "faep/client/client.h"
#include "tests/integration/wire_client.h"

namespace {

using faep::client::Client;
using faep::client::json;
using faep::client::Message;

const std::string kBin = FAEP_BIN_DIR;
const std::string kData = FAEP_TEST_DATA_DIR;
const std::string kSource = std::string(FAEP_TEST_DATA_DIR) + "/../..";

int run(const std::string& cmd) {
  const int rc = std::system(("timeout 300 " + cmd).c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

using faep::testing::ServerProcess;

// A client that writes everything it sends and receives as a transcript in recording format,
// validated against the schemas at the end.
class Transcript {
 public:
  explicit Transcript(const std::string& path) : out_(path) { out_ << json{{"format", "faep-recording/1"}, {"protocol", "faep/1"}, {"session", "transcript"}, {"created_unix_s", 0.0}}.dump() << "\n"; }
  void in(const json& m) { write("in", m); }
  void out(const json& m) { write("out", m); }

 private:
  void write(const char* dir, json m) {
    m.erase("attachment_bytes");
    out_ << json{{"seq", seq_++}, {"t_s", 0.0}, {"dir", dir}, {"msg", m}}.dump() << "\n";
    out_.flush();
  }
  std::ofstream out_;
  int seq_ = 0;
};

class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("faep_server_test_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_ / "rec");
    server_ = new ServerProcess("--max-sessions 4 --max-line-bytes 65536 --max-attachment-bytes 2000000 --record " +
                                (dir_ / "rec").string());
    transcript_ = new Transcript((dir_ / "transcript.ndjson").string());
  }
  static void TearDownTestSuite() {
    delete transcript_;
    EXPECT_EQ(server_->stop(), 0) << "faep serve did not stop cleanly on SIGTERM";
    delete server_;
    // Every message the server emitted (session recordings and this suite's transcript).
    std::string files;
    for (const auto& e : std::filesystem::directory_iterator(dir_ / "rec")) files += " " + e.path().string();
    EXPECT_EQ(run("/usr/bin/python3 " + kSource + "/proto-json/tools/validate_messages.py --transcript " +
                  (dir_ / "transcript.ndjson").string() + files),
              0);
    std::filesystem::remove_all(dir_);
  }

  void connect(Client* c) {
    std::string why;
    ASSERT_GT(server_->port(), 0);
    ASSERT_TRUE(c->connect("127.0.0.1", server_->port(), &why)) << why;
    transcript_->out({{"method", "hello"}, {"params", c->serverHello()}});
  }
  Message call(Client& c, const std::string& method, const json& params, const std::string& att = "") {
    Message m;
    std::string why;
    EXPECT_TRUE(c.call(method, params, &m, &why, att)) << why;
    transcript_->in({{"id", m.msg.value("id", json())}, {"method", method}, {"params", params}});
    for (const auto& n : c.pending()) {
      transcript_->out(n.msg);
      notifications_.push_back(n.msg);
    }
    c.pending().clear();
    transcript_->out(m.msg);
    return m;
  }
  // The notifications call() has seen (trajectory, status) of session sid with this method.
  std::vector<json> seen(const std::string& sid, const std::string& method) const {
    std::vector<json> out;
    for (const auto& n : notifications_)
      if (n.value("method", "") == method && n["params"].value("session", "") == sid) out.push_back(n["params"]);
    return out;
  }
  std::string session(Client& c) {
    Message m = call(c, "session.create",
                     {{"exploration_box", {{"min", {-4, -4, 0}}, {"max", {4, 4, 2}}}},
                      {"camera", {{"width", 8}, {"height", 6}, {"fx", 4.767}, {"fy", 5.196}, {"cx", 4}, {"cy", 3}}}});
    EXPECT_TRUE(m.msg.contains("result")) << m.msg.dump();
    return m.msg["result"].value("session", "");
  }
  static json errorOf(const Message& m) { return m.msg.contains("error") ? m.msg["error"] : json(); }
  static json depthParams(const std::string& sid, double stamp) {
    return {{"session", sid}, {"stamp", stamp}, {"pose", {{"position", {-2.8, -2.7, 1.0}}, {"orientation", {0.5, -0.5, 0.5, -0.5}}}},
            {"encoding", "16UC1"}, {"width", 8}, {"height", 6}};
  }
  static std::string depthBytes() { return std::string(8 * 6 * 2, '\x10'); }

  std::vector<json> notifications_;
  static inline std::filesystem::path dir_;
  static inline ServerProcess* server_ = nullptr;
  static inline Transcript* transcript_ = nullptr;
};

TEST_F(ServerTest, FramesGetRepliesAndTrajectories) {
  Client c;
  connect(&c);
  const std::string sid = session(c);
  ASSERT_FALSE(sid.empty());
  EXPECT_TRUE(call(c, "explore.start", {{"session", sid}}).msg.contains("result"));
  std::string why;
  ASSERT_TRUE(c.notify("odometry", {{"session", sid}, {"stamp", 0.0}, {"position", {-2.8, -2.7, 1.0}}, {"yaw", 0.0}}, &why));
  Message r = call(c, "frame.depth", depthParams(sid, 0.0), depthBytes());
  ASSERT_TRUE(r.msg.contains("result")) << r.msg.dump();
  EXPECT_GT(r.msg["result"]["explored_volume_m3"].get<double>(), 0.0);
  // base64 instead of an attachment
  json p = depthParams(sid, 0.1);
  p["data"] = "EBAQEBAQ";  // 6 bytes: wrong size
  EXPECT_EQ(errorOf(call(c, "frame.depth", p))["class"], "bad_frame");
  EXPECT_TRUE(call(c, "frontiers.get", {{"session", sid}}).msg.contains("result"));
  Message m = call(c, "map.get", {{"session", sid}});
  ASSERT_TRUE(m.msg.contains("result"));
  EXPECT_EQ(m.attachment.size(), m.msg["result"]["bytes"].get<size_t>());
  EXPECT_TRUE(call(c, "stats", {{"session", sid}}).msg.contains("result"));
  EXPECT_TRUE(call(c, "stats", json::object()).msg.contains("result"));
  EXPECT_TRUE(call(c, "session.close", {{"session", sid}}).msg.contains("result"));
  EXPECT_EQ(errorOf(call(c, "stats", {{"session", sid}}))["class"], "session_not_found");
}

TEST_F(ServerTest, BadRequestsGetTypedErrors) {
  Client c;
  connect(&c);
  const std::string sid = session(c);
  EXPECT_EQ(errorOf(call(c, "no.such.method", json::object()))["class"], "method_not_found");
  json missing = depthParams(sid, 0.0);
  missing.erase("stamp");
  json e = errorOf(call(c, "frame.depth", missing, depthBytes()));
  EXPECT_EQ(e["class"], "invalid_params");
  EXPECT_EQ(e["data"]["field"], "params.stamp");
  json mistyped = depthParams(sid, 0.0);
  mistyped["stamp"] = "now";
  e = errorOf(call(c, "frame.depth", mistyped, depthBytes()));
  EXPECT_EQ(e["class"], "invalid_params");
  EXPECT_NE(e["message"].get<std::string>().find("expected a number"), std::string::npos);
  json size = depthParams(sid, 0.0);
  size["width"] = 16;
  EXPECT_EQ(errorOf(call(c, "frame.depth", size, depthBytes()))["class"], "bad_frame");
  EXPECT_EQ(errorOf(call(c, "frame.depth", depthParams(sid, 0.0), depthBytes().substr(10)))["class"], "bad_frame");
  json quat = depthParams(sid, 0.0);
  quat["pose"]["orientation"] = {1.0, 0.3, 0.0, 0.0};
  EXPECT_EQ(errorOf(call(c, "frame.depth", quat, depthBytes()))["class"], "bad_pose");
  json nan_pose = depthParams(sid, 0.0);
  nan_pose["pose"]["position"] = {0.0, nullptr, 1.0};  // what json writers make of NaN
  EXPECT_EQ(errorOf(call(c, "frame.depth", nan_pose, depthBytes()))["class"], "bad_pose");
  EXPECT_EQ(errorOf(call(c, "odometry", {{"session", sid}, {"stamp", 0}, {"position", {1, 2}}, {"yaw", 0}}))["class"],
            "invalid_params");
  EXPECT_EQ(errorOf(call(c, "session.create", {{"exploration_box", {{"min", {0, 0, 0}}, {"max", {1, 1, 1}}}},
                                               {"config", {{"map", {{"resolution_m", "fine"}}}}}}))["class"],
            "invalid_config");
  EXPECT_EQ(errorOf(call(c, "session.create", {{"exploration_box", {{"min", {0, 0, 0}}, {"max", {1, 1, 1}}}},
                                               {"planner", "nope"}}))["class"],
            "invalid_params");
  EXPECT_EQ(errorOf(call(c, "frame.depth", depthParams("s999", 0.0), depthBytes()))["class"], "session_not_found");
  // The session still works after all that.
  EXPECT_TRUE(call(c, "frame.depth", depthParams(sid, 0.0), depthBytes()).msg.contains("result"));
}

TEST_F(ServerTest, MalformedLinesKeepFraming) {
  Client c;
  connect(&c);
  const std::string sid = session(c);
  std::string why;
  auto rawThenCheck = [&](const std::string& bytes, const std::string& cls) {
    ASSERT_TRUE(c.sendRaw(bytes, &why)) << why;
    Message m;
    ASSERT_TRUE(c.call("session.list", json::object(), &m, &why)) << why;
    EXPECT_TRUE(m.msg.contains("result"));
    bool found = false;
    for (const auto& n : c.pending()) {
      transcript_->out(n.msg);
      if (n.isError() && n.msg["error"]["class"] == cls) found = true;
    }
    c.pending().clear();
    EXPECT_TRUE(found) << "expected an error of class " << cls;
  };
  rawThenCheck("{not json\n", "parse_error");
  rawThenCheck("{\"id\": 1, \"method\": \"stats\", \"params\": {\"x\": NaN}}\n", "parse_error");
  rawThenCheck("[1, 2, 3]\n", "invalid_request");
  rawThenCheck("{\"id\": 5}\n", "invalid_request");
  rawThenCheck(std::string(70000, 'x') + "\n", "line_too_long");
  json big = depthParams(sid, 0.0);
  std::string huge(2000001, '\0');
  rawThenCheck(json{{"id", 77}, {"method", "frame.depth"}, {"params", big}, {"attachment_bytes", huge.size()}}.dump() + "\n" + huge,
               "attachment_too_large");
  EXPECT_TRUE(call(c, "frame.depth", depthParams(sid, 0.0), depthBytes()).msg.contains("result"));
}

TEST_F(ServerTest, UnrecoverableFramingClosesWithFinalError) {
  Client c;
  connect(&c);
  std::string why;
  ASSERT_TRUE(c.sendRaw("{\"id\": 1, \"method\": \"frame.depth\", \"attachment_bytes\": -5}\n", &why));
  Message m;
  ASSERT_TRUE(c.next(&m, &why)) << why;
  transcript_->out(m.msg);
  EXPECT_EQ(m.msg["error"]["class"], "framing_error");
  EXPECT_FALSE(c.next(&m, &why)) << "the connection must be closed";
}

TEST_F(ServerTest, VanishingClientDoesNotDisturbOtherSessions) {
  Client a, b;
  connect(&a);
  connect(&b);
  const std::string sa = session(a), sb = session(b);
  std::string why;
  // a dies in the middle of an attachment
  json head = {{"id", 1}, {"method", "frame.depth"}, {"params", depthParams(sa, 0.0)}, {"attachment_bytes", 96}};
  ASSERT_TRUE(a.sendRaw(head.dump() + "\n" + std::string(20, '\x01'), &why));
  a.close();
  // b is unaffected, and can't see a's session
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(call(b, "frame.depth", depthParams(sb, 0.1 * i), depthBytes()).msg.contains("result"));
  EXPECT_EQ(errorOf(call(b, "stats", {{"session", sa}}))["class"], "session_not_found");
  EXPECT_TRUE(call(b, "session.close", {{"session", sb}}).msg.contains("result"));
}

// The C++ client's resume helper reports the server's error class.
TEST_F(ServerTest, ClientResumeSessionReportsTheErrorClass) {
  Client a, b;
  connect(&a);
  connect(&b);
  faep::client::ResumedSession res;
  std::string why, cls;
  EXPECT_FALSE(b.resumeSession("s999", "0123", &res, &why, &cls));
  EXPECT_EQ(cls, "session_not_found") << why;
  EXPECT_NE(why.find("session.resume: session_not_found"), std::string::npos) << why;
  EXPECT_FALSE(b.resumeSession("", "0123", &res, &why, &cls));
  EXPECT_EQ(cls, "invalid_params");
  EXPECT_FALSE(b.resumeSession("s1", "", &res, &why, &cls));
  EXPECT_EQ(cls, "invalid_params");
  EXPECT_NE(why.find("secret"), std::string::npos) << why;
  // Without the secret a session is not b's to know about; with it (faep/1.1) b takes it over from
  // a (the connection the client lost), and a cannot resume it back without the secret either.
  Message created = call(a, "session.create",
                         {{"exploration_box", {{"min", {-4, -4, 0}}, {"max", {4, 4, 2}}}},
                          {"camera", {{"width", 8}, {"height", 6}, {"fx", 4.767}, {"fy", 5.196}, {"cx", 4}, {"cy", 3}}}});
  ASSERT_TRUE(created.msg.contains("result")) << created.msg.dump();
  const std::string sa = created.msg["result"]["session"], secret = created.msg["result"]["secret"];
  EXPECT_FALSE(b.resumeSession(sa, "0123", &res, &why, &cls));
  EXPECT_EQ(cls, "session_not_found") << why;
  EXPECT_TRUE(b.resumeSession(sa, secret, &res, &why, &cls)) << why;
  EXPECT_FALSE(b.resumeSession(sa, secret, &res, &why, &cls));  // already b's
  EXPECT_EQ(cls, "wrong_state") << why;
  // Reconnecting gives up after the timeout with the last failure.
  EXPECT_FALSE(b.reconnectAndResume("127.0.0.1", server_->port(), "", "s999", "0123", 0.2, &res, &why, 50));
  EXPECT_NE(why.find("session_not_found"), std::string::npos) << why;
}

TEST_F(ServerTest, SessionLimit) {
  Client c;
  connect(&c);
  std::vector<std::string> ids;
  json err;
  for (int i = 0; i < 6 && err.is_null(); ++i) {
    Message m = call(c, "session.create", {{"exploration_box", {{"min", {0, 0, 0}}, {"max", {1, 1, 1}}}}});
    if (m.msg.contains("result")) ids.push_back(m.msg["result"]["session"]);
    else err = m.msg["error"];
  }
  EXPECT_EQ(err["class"], "session_limit");
  for (const auto& id : ids) call(c, "session.close", {{"session", id}});
}

TEST_F(ServerTest, SimVehicleMatchesExploreInLockstep) {
  const std::string out = (dir_ / "cmp").string();
  const std::string common = " --scene maze --planner classic --seed 1 --compute-time zero --time-limit-s 6";
  ASSERT_EQ(run(kBin + "/faep explore" + common + " --out " + out + "/ex > /dev/null"), 0);
  ASSERT_EQ(run(kBin + "/faep sim-vehicle --connect 127.0.0.1:" + std::to_string(server_->port()) + common + " --out " +
                out + "/sv > /dev/null"),
            0);
  auto load = [](const std::string& p) {
    std::ifstream in(p);
    json j = json::parse(in);
    j.erase("wall_time_s");
    j.erase("realtime_factor");
    // How the simulator rendered (explore renders the next frame ahead and prepares part of its
    // integration there; sim-vehicle does not).
    j.erase("frames_rendered_ahead");
    j["stage_ms"].erase("integrate_prepare");
    for (auto& [k, v] : j["stage_ms"].items()) v = v["count"];  // timings are wall times
    return j;
  };
  EXPECT_EQ(load(out + "/ex/report.json"), load(out + "/sv/report.json"));
  for (const char* f : {"progress.csv", "trajectory.csv"}) {
    std::ifstream a(out + "/ex/" + f), b(out + "/sv/" + f);
    std::stringstream sa, sb;
    sa << a.rdbuf();
    sb << b.rdbuf();
    EXPECT_EQ(sa.str(), sb.str()) << f;
  }
}

// Live mode plans beside ingestion: frames sent back to back as notifications (nobody waits for
// a reply) keep being fused while the planner thread plans. With frames skipped under load (the
// old live mode) `frames` in stats would fall short of the frames sent.
TEST_F(ServerTest, LiveSessionFusesEveryFrameWhilePlanning) {
  Client c;
  connect(&c);
  // A 64 x 48 camera (80 x 60 deg) seeing a wall 3 m ahead: enough for frontiers with viewpoints
  // (the 8 x 6 camera of the other tests sees too few cells for a frontier cluster).
  Message created = call(c, "session.create",
                         {{"mode", "live"},
                          {"exploration_box", {{"min", {-4, -4, 0}}, {"max", {4, 4, 2}}}},
                          {"camera", {{"width", 64}, {"height", 48}, {"fx", 38.14}, {"fy", 41.57}, {"cx", 32}, {"cy", 24}}}});
  ASSERT_TRUE(created.msg.contains("result")) << created.msg.dump();
  const std::string sid = created.msg["result"]["session"];
  EXPECT_EQ(created.msg["result"]["mode"], "live");
  EXPECT_TRUE(call(c, "explore.start", {{"session", sid}}).msg.contains("result"));
  std::string why;
  auto odometry = [&](double stamp) {
    ASSERT_TRUE(c.notify("odometry", {{"session", sid}, {"stamp", stamp}, {"position", {-2.8, -2.7, 1.0}}, {"yaw", 0.0}}, &why))
        << why;
  };
  auto frame = [&](double stamp) {
    json p = depthParams(sid, stamp);
    p["width"] = 64;
    p["height"] = 48;
    return p;
  };
  std::string wall;
  for (int i = 0; i < 64 * 48; ++i) wall += std::string("\xb8\x0b", 2);  // 3000 mm, little endian
  odometry(0.0);
  const int kBurst = 300;
  int sent = 0;
  for (; sent < kBurst; ++sent) {
    const json p = frame(0.01 * sent);
    ASSERT_TRUE(c.notify("frame.depth", p, &why, wall)) << why;
    transcript_->in({{"method", "frame.depth"}, {"params", p}});
  }
  // stats goes through the worker (after every frame above is fused) to the planner thread
  // (after it took them all over).
  Message st = call(c, "stats", {{"session", sid}});
  ASSERT_TRUE(st.msg.contains("result")) << st.msg.dump();
  EXPECT_EQ(st.msg["result"]["frames"].get<int>(), kBurst);
  EXPECT_EQ(st.msg["result"]["planner_frames"].get<int>(), kBurst);
  EXPECT_EQ(st.msg["result"]["stage_ms"]["integrate"]["count"].get<int>(), kBurst);
  EXPECT_GE(st.msg["result"]["stage_ms"]["map_sync"]["count"].get<int>(), 1);
  // Status after a plan: how many frames were fused that the plan did not see yet.
  int fused_meanwhile = 0;
  for (const auto& n : seen(sid, "status")) {
    EXPECT_LE(n["planner_frames"].get<int>(), n["frames"].get<int>());
    fused_meanwhile = std::max(fused_meanwhile, n["frames"].get<int>() - n["planner_frames"].get<int>());
  }
  // A plan comes as a trajectory notification; until it does, go on streaming (bounded).
  for (int i = 0; i < 200 && seen(sid, "trajectory").empty(); ++i, ++sent) {
    odometry(0.01 * sent);
    Message r = call(c, "frame.depth", frame(0.01 * sent), wall);
    ASSERT_TRUE(r.msg.contains("result")) << r.msg.dump();
    EXPECT_TRUE(r.msg["result"]["plan"].is_null()) << "live frame replies carry no plan";
  }
  const std::vector<json> trajectories = seen(sid, "trajectory");
  ASSERT_FALSE(trajectories.empty()) << "no trajectory after " << sent << " frames";
  EXPECT_GE(trajectories.front()["activation_stamp"].get<double>(), trajectories.front()["start_stamp"].get<double>());
  st = call(c, "stats", {{"session", sid}});
  EXPECT_EQ(st.msg["result"]["frames"].get<int>(), sent);
  EXPECT_EQ(st.msg["result"]["planner_frames"].get<int>(), sent);
  EXPECT_GE(st.msg["result"]["replans"].get<int>(), 1);
  // The map holds every frame: it answers like a lockstep session's.
  Message m = call(c, "map.get", {{"session", sid}});
  ASSERT_TRUE(m.msg.contains("result"));
  EXPECT_GT(m.msg["result"]["explored_volume_m3"].get<double>(), 0.0);
  EXPECT_TRUE(call(c, "frontiers.get", {{"session", sid}}).msg.contains("result"));
  std::printf("live: %d frames, %zu trajectories, %d plans; at most %d frames fused ahead of the planner\n", sent,
              trajectories.size(), st.msg["result"]["replans"].get<int>(), fused_meanwhile);
  EXPECT_TRUE(call(c, "session.close", {{"session", sid}}).msg.contains("result"));
}

// The simulated vehicle flies a live session in real time: it takes trajectories as they come.
TEST_F(ServerTest, SimVehicleFliesALiveSession) {
  const std::string out = (dir_ / "live").string();
  ASSERT_EQ(run(kBin + "/faep sim-vehicle --connect 127.0.0.1:" + std::to_string(server_->port()) +
                " --mode live --scene maze --planner classic --seed 1 --time-limit-s 4 --out " + out + " > /dev/null"),
            0);
  std::ifstream in(out + "/report.json");
  const json report = json::parse(in);
  // How far it flies in 4 s depends on the timing (the classic planner cuts a trajectory to the
  // segment being flown when its target gets covered meanwhile): not asserted.
  EXPECT_GE(report["replans"].get<int>(), 1);
  EXPECT_EQ(report["frames_integrated"].get<int>(), 121);  // 4 s at 30 Hz, frame 0 included
  EXPECT_GT(report["explored_volume_m3"].get<double>(), 0.0);
}

TEST_F(ServerTest, CommittedRecordingReplays) {
  const std::string rec = kData + "/recordings/maze_4s.ndjson";
  EXPECT_EQ(run(kBin + "/faep replay " + rec + " > /dev/null"), 0) << "in-process server";
  EXPECT_EQ(run(kBin + "/faep replay " + rec + " --connect 127.0.0.1:" + std::to_string(server_->port()) + " > /dev/null"), 0);
}

}  // namespace
