// Shared by the hostile-input tests (hostile_test.cpp, hostile_server_test.cpp; issue #19): the
// fresh-client check, typed-error check, request builders and a scratch folder.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <string>

#include "tests/integration/wire_client.h"

namespace faep::testing::hostile {

namespace fs = std::filesystem;

// The bound on a fresh client's hello while an attack runs.
constexpr double kFreshReplyMs = 100.0;

// Connect, read the server's hello, send ours, read the reply: wall time in ms (-1: no reply).
inline double freshHelloMs(uint16_t port, const std::string& token = "") {
  const auto t0 = std::chrono::steady_clock::now();
  Raw r(port, 5.0);
  if (!r.ok() || !r.hello(token).contains("result")) return -1.0;
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The server is up and a fresh client is answered in time. Slack for a loaded host: up to three
// fresh clients, one after the other; the fastest counts (a stalled server fails all three).
inline void expectServing(const ServerProcess& srv, const std::string& token = "") {
  EXPECT_TRUE(srv.alive()) << "faep serve died";
  double best = -1.0;
  for (int attempt = 0; attempt < 3 && !(best >= 0.0 && best < kFreshReplyMs); ++attempt) {
    const double ms = freshHelloMs(srv.port(), token);
    if (ms >= 0.0 && (best < 0.0 || ms < best)) best = ms;
  }
  EXPECT_GE(best, 0.0) << "a fresh client got no hello reply";
  EXPECT_LT(best, kFreshReplyMs) << "three fresh clients in a row waited at least " << best << " ms for their hello reply";
}

// The reply's typed error: class and data.field.
inline void expectError(const json& reply, const std::string& cls, const std::string& field = "") {
  ASSERT_TRUE(reply.contains("error")) << reply.dump().substr(0, 400);
  EXPECT_EQ(reply["error"]["class"], cls) << reply.dump().substr(0, 400);
  if (!field.empty()) {
    EXPECT_EQ(reply["error"]["data"].value("field", ""), field) << reply.dump().substr(0, 400);
  }
  EXPECT_FALSE(reply["error"]["message"].get<std::string>().empty());
}

inline std::string nested(int depth, const std::string& open, const std::string& close) {
  std::string s;
  for (int i = 0; i < depth; ++i) s += open;
  for (int i = 0; i < depth; ++i) s += close;
  return s;
}

inline json camera() { return {{"width", 8}, {"height", 6}, {"fx", 4.767}, {"fy", 5.196}, {"cx", 4}, {"cy", 3}}; }
inline json createParams() {
  return {{"exploration_box", {{"min", {-2, -2, 0}}, {"max", {2, 2, 2}}}}, {"camera", camera()}};
}
inline json depthParams(const std::string& sid, double stamp, const json& position = {0.0, 0.0, 1.0}) {
  return {{"session", sid}, {"stamp", stamp}, {"pose", {{"position", position}, {"orientation", {0.5, -0.5, 0.5, -0.5}}}},
          {"encoding", "16UC1"}, {"width", 8}, {"height", 6}};
}
inline const std::string kDepth(8 * 6 * 2, '\x10');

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

inline json create(Raw& r, json params = createParams(), const std::string& id = "c") {
  return r.call(req(id, "session.create", params), id);
}

}  // namespace faep::testing::hostile
