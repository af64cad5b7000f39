// Hostile input against `faep serve` that needs a server of its own (issue #19): the planning
// budget (4), a client that never reads (5), refused creates and busy closes (6), unauthenticated
// connections (7), session takeover (8), --token-file and --state-dir (lesser). Each asserts the
// typed error, that the server is still up and that a fresh client's hello comes within 100 ms.
#include <gtest/gtest.h>

#include <algorithm>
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

// 4, the per-call planning budget: a call that runs longer than --planning-budget-s ends its session
// with internal_error (naming the session); the server and the other sessions go on. The budget is
// 1 ms, which one frame of this camera exceeds on any host (307 200 rays of 14.8 m through 0.1 m
// voxels, tens of millions of voxel steps); the tick sees a call that finished between two of its
// looks too, so the test does not depend on how long the frame takes.
TEST(HostileBudget, ACallOverThePlanningBudgetEndsItsSession) {
  ServerProcess srv("--planning-budget-s 0.001 --max-request-rate 0");
  ASSERT_GT(srv.port(), 0);
  Raw r(srv.port());
  ASSERT_TRUE(r.hello().contains("result"));
  const int w = 640, h = 480;
  json p = createParams();
  p["exploration_box"] = {{"min", {-20, -20, 0}}, {"max", {20, 20, 4}}};
  p["camera"] = {{"width", w}, {"height", h}, {"fx", 320.0}, {"fy", 320.0}, {"cx", w / 2}, {"cy", h / 2}};
  p["config"] = {{"sensing", {{"max_range_m", 15.0}, {"pixel_skip", 1}}}};
  // Whatever arrives before the create reply counts too (an error line has no id).
  std::vector<json> seen;
  const json c = r.call(req("c", "session.create", p), "c", &seen);
  ASSERT_TRUE(c.contains("result")) << c.dump().substr(0, 400);
  const std::string sid = c["result"]["session"];
  std::string img(static_cast<size_t>(w) * h * 2, '\0');
  for (size_t i = 0; i < img.size(); i += 2) img[i + 1] = '\x3a';  // 0x3a00 mm = 14.8 m
  json d = depthParams(sid, 1.0);
  d["width"] = w;
  d["height"] = h;
  r.send(withAttachment(1, "frame.depth", d, img));
  const auto isEnd = [](const json& e) { return e.contains("error") && e["error"]["class"] == "internal_error"; };
  json m;
  bool ended = std::any_of(seen.begin(), seen.end(), isEnd);
  for (int n = 0; n < 40 && !ended && r.next(&m); ++n) {
    seen.push_back(m);
    ended = isEnd(m);
  }
  for (const json& e : seen) {
    if (!isEnd(e)) continue;
    EXPECT_EQ(e["error"]["data"]["session"], sid) << e.dump();
    EXPECT_NE(e["error"]["message"].get<std::string>().find("--planning-budget-s"), std::string::npos) << e.dump();
  }
  EXPECT_TRUE(ended) << "no internal_error for the session over its budget";
  expectServing(srv);
  expectError(r.call(req(2, "stats", {{"session", sid}}), 2), "session_not_found", "params.session");
  EXPECT_EQ(srv.stop(), 0);
}

// 5. A client that sends megabytes of requests and never reads its replies: the other clients are
// served, and that client is cut off with at most one `overloaded`. (Junk lines instead would end
// at --max-consecutive-errors: hostile_fairness_test.cpp.)
TEST(HostileOverload, AClientThatNeverReadsIsCutOffWithOneOverloaded) {
  ServerProcess srv("--max-outgoing-bytes 65536 --max-request-rate 0");
  ASSERT_GT(srv.port(), 0);
  Raw junk(srv.port(), 20.0);
  std::atomic<bool> sent_all{false};
  std::thread sender([&] {
    const std::string chunk(64 * 1024, '\n');
    std::string lines;
    for (int i = 0; i < 1500; ++i) lines += req(i, "session.list", json::object()) + "\n";  // about 64 KiB
    bool ok = true;
    // About 64 MiB: more than loopback socket buffers hold (several MiB), so a server that stopped
    // reading and closed makes the send fail.
    for (int i = 0; i < 1024 && ok; ++i) ok = junk.send(lines);
    sent_all = ok;
  });
  for (int i = 0; i < 5; ++i) {
    expectServing(srv);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  sender.join();
  // Now read what that client got: replies, at most one overloaded, then the close.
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
  EXPECT_FALSE(sent_all) << "64 MiB of junk were accepted from a client that never read";
  expectServing(srv);
  EXPECT_EQ(srv.stop(), 0);
}

// 6. Refused session.create requests allocate nothing and cost nothing; closing sessions with
// queued work does not stall others.
TEST(HostileSessions, RefusedCreatesAndBusyClosesDoNotStallOthers) {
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
TEST(HostileConnections, UnauthenticatedConnectionsCannotLockOutTheTokenHolder) {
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

// 8. A wrong secret changes nothing: resume attempts with the right id and a wrong secret, while the
// owner is connected and after it left, leave the session resumable with its own secret (once such
// an attempt released the session's lease, so its final snapshot was skipped and it was lost).
TEST(HostileResume, AWrongSecretLeavesTheSessionResumable) {
  Scratch s("resume_wrong");
  // No periodic snapshot: the session's only file is the one written when its owner leaves.
  ServerProcess srv("--state-dir " + (s.dir / "state").string() + " --snapshot-interval-s 1000 --max-request-rate 0");
  ASSERT_GT(srv.port(), 0);
  Raw owner(srv.port());
  ASSERT_TRUE(owner.hello().contains("result"));
  const json c = create(owner);
  ASSERT_TRUE(c.contains("result")) << c.dump();
  const std::string sid = c["result"]["session"], secret = c["result"]["secret"];
  Raw thief(srv.port());
  ASSERT_TRUE(thief.hello().contains("result"));
  const std::string wrong(secret.size(), secret[0] == '0' ? '1' : '0');
  expectError(thief.call(req(1, "session.resume", {{"session", sid}, {"secret", wrong}}), 1), "session_not_found");
  owner.closeNow();  // detached: parked with its final snapshot
  expectError(thief.call(req(2, "session.resume", {{"session", sid}, {"secret", wrong}}), 2), "session_not_found");
  Raw back(srv.port());
  ASSERT_TRUE(back.hello().contains("result"));
  json res;
  // The owner's close may not have reached the server yet: then the resume takes the session over
  // from that (half-open) connection, which is as good.
  res = back.call(req(3, "session.resume", {{"session", sid}, {"secret", secret}}), 3);
  ASSERT_TRUE(res.contains("result")) << res.dump();
  EXPECT_TRUE(res["result"]["resumed"].get<bool>());
  expectServing(srv);
  EXPECT_EQ(srv.stop(), 0);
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
TEST(HostileLesser, StateDirStartUpDeletesNothingItDidNotWrite) {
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

}  // namespace
