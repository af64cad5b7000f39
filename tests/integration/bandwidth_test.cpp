// Bandwidth features of faep/1.1 from PROTOCOL.md alone, against `faep serve` on loopback: the
// decimated frame advertised in session.create's result.frame maps as the full frame (map.get's
// bytes equal), wrong sizes and zstd bombs are typed errors, stats' bytes_in / bytes_out, and
// compressed recordings (faep-recording/2) that `faep replay` replays.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "faep/proto/depth_codec.h"
#include "faep/proto/messages.h"
#include "tests/integration/cli_run.h"
#include "tests/integration/wire_client.h"

namespace {

using namespace faep::testing;  // json, Raw, ServerProcess

class Bandwidth : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = faep::test::freshTempDir("bandwidth");
    std::filesystem::create_directories(dir_ / "rec");
    server_ = new ServerProcess("--max-sessions 8 --record " + (dir_ / "rec").string());
  }
  static void TearDownTestSuite() {
    EXPECT_EQ(server_->stop(), 0);
    delete server_;
    std::filesystem::remove_all(dir_);
  }
  std::unique_ptr<Raw> connect() {
    auto r = std::make_unique<Raw>(server_->port(), 60.0);
    EXPECT_FALSE(r->hello().is_null());
    return r;
  }
  // Sends one request (line + attachment, counted in *sent) and returns its reply; the other
  // lines before it go to *before.
  json call(Raw& r, const std::string& method, const json& params, const std::string& att = "",
            std::vector<json>* before = nullptr, size_t* sent = nullptr) {
    json msg = {{"id", ++id_}, {"method", method}, {"params", params}};
    if (!att.empty()) msg["attachment_bytes"] = att.size();
    const std::string line = msg.dump() + "\n" + att;
    if (sent) *sent += line.size();
    EXPECT_TRUE(r.send(line));
    json m;
    while (r.next(&m)) {
      if (m.contains("id") && m["id"] == id_) return m;
      if (before) before->push_back(m);
    }
    return json();
  }
  // 64 x 48, f 51.2, c (31.75, 24.25), pixel_skip k: the decimated frame is ceil(64 / k) x ceil(48 / k).
  static json camera() { return {{"width", 64}, {"height", 48}, {"fx", 51.2}, {"fy", 51.2}, {"cx", 31.75}, {"cy", 24.25}}; }
  static json createParams(int skip) {
    return {{"exploration_box", {{"min", {-4, -4, 0}}, {"max", {4, 4, 2}}}}, {"camera", camera()},
            {"config", {{"sensing", {{"pixel_skip", skip}}}}}};
  }
  static json frameParams(const std::string& sid, double stamp, int w, int h, const std::string& enc = "16UC1") {
    return {{"session", sid}, {"stamp", stamp},
            {"pose", {{"position", {-2.8, -2.7, 1.0}}, {"orientation", {0.5, -0.5, 0.5, -0.5}}}},
            {"encoding", enc}, {"width", w}, {"height", h}};
  }
  // A 16UC1 image (little endian, row-major) with depths varying per pixel, some 0 (no return).
  static std::string fullFrame(int w, int h) {
    std::string b(static_cast<size_t>(w) * h * 2, '\0');
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const int k = (u * 7 + v * 13) % 37;
        const uint16_t mm = k == 0 ? 0 : static_cast<uint16_t>(700 + 90 * k);
        b[2 * (v * w + u)] = static_cast<char>(mm & 0xff);
        b[2 * (v * w + u) + 1] = static_cast<char>(mm >> 8);
      }
    return b;
  }
  // PROTOCOL.md: pixel (i, j) of the decimated frame is pixel (i * k, j * k) of the full one.
  static std::string decimate(const std::string& full, int w, int h, int k, int dw, int dh) {
    std::string d(static_cast<size_t>(dw) * dh * 2, '\0');
    for (int j = 0; j < dh; ++j)
      for (int i = 0; i < dw; ++i) d.replace(2 * (j * dw + i), 2, full, 2 * (j * k * w + i * k), 2);
    (void)h;
    return d;
  }
  static json errorOf(const json& m) { return m.contains("error") ? m["error"] : json(); }
  static inline std::filesystem::path dir_;
  static inline ServerProcess* server_ = nullptr;
  int id_ = 0;
};

TEST_F(Bandwidth, DecimatedFrameMapsAsTheFullFrame) {
  for (const int k : {2, 3}) {
    auto r = connect();
    const json a = call(*r, "session.create", createParams(k));
    const json b = call(*r, "session.create", createParams(k));
    ASSERT_TRUE(b.contains("result")) << b.dump();
    const json f = b["result"]["frame"];
    const int dw = (64 + k - 1) / k, dh = (48 + k - 1) / k;
    EXPECT_EQ(f["width"], dw);
    EXPECT_EQ(f["height"], dh);
    EXPECT_DOUBLE_EQ(f["fx"].get<double>(), 51.2 / k);
    EXPECT_DOUBLE_EQ(f["cx"].get<double>(), 31.75 / k);
    EXPECT_DOUBLE_EQ(f["cy"].get<double>(), 24.25 / k);
    EXPECT_EQ(f["pixel_skip"], k);
    EXPECT_GT(f["rate_hz"].get<double>(), 0.0);
    const std::string sa = a["result"]["session"], sb = b["result"]["session"];
    const std::string full = fullFrame(64, 48), small = decimate(full, 64, 48, k, dw, dh);
    const json ra = call(*r, "frame.depth", frameParams(sa, 0.0, 64, 48), full);
    const json rb = call(*r, "frame.depth", frameParams(sb, 0.0, dw, dh), small);
    ASSERT_TRUE(rb.contains("result")) << rb.dump();
    EXPECT_GT(ra["result"]["rays_cast"].get<int>(), 0);
    EXPECT_EQ(ra["result"]["rays_cast"], rb["result"]["rays_cast"]);
    EXPECT_EQ(ra["result"]["explored_volume_m3"], rb["result"]["explored_volume_m3"]);
    // The maps, byte for byte (octomap-bt in base64).
    const json ma = call(*r, "map.get", {{"session", sa}, {"encoding", "base64"}});
    const json mb = call(*r, "map.get", {{"session", sb}, {"encoding", "base64"}});
    ASSERT_TRUE(ma["result"].contains("data")) << ma.dump().substr(0, 300);
    EXPECT_GT(ma["result"]["bytes"].get<int>(), 100);
    EXPECT_EQ(ma["result"]["data"], mb["result"]["data"]) << "pixel_skip " << k;
    // A size that is neither: bad_frame naming the field, the value and both accepted sizes.
    const json bad = call(*r, "frame.depth", frameParams(sb, 0.1, dw + 1, dh), std::string((dw + 1) * dh * 2, '\0'));
    EXPECT_EQ(errorOf(bad)["class"], "bad_frame");
    EXPECT_EQ(errorOf(bad)["data"]["field"], "params.width");
    EXPECT_EQ(errorOf(bad)["data"]["got"], json({dw + 1, dh}));
    EXPECT_EQ(errorOf(bad)["data"]["expected"], json({{64, 48}, {dw, dh}}));
    EXPECT_NE(errorOf(bad)["message"].get<std::string>().find(std::to_string(dw) + " x " + std::to_string(dh)),
              std::string::npos);
  }
}

TEST_F(Bandwidth, ZstdFramesThatDoNotDecodeAreBadFrames) {
  auto r = connect();
  const std::string sid = call(*r, "session.create", createParams(2))["result"]["session"];
  const std::string full = fullFrame(64, 48);
  const std::string z = faep::proto::zstdCompress(full);
  const std::string bomb = faep::proto::zstdCompress(std::string(64u << 20, '\0'));  // 64 MiB in a few kB
  for (const std::string& payload : {z.substr(0, z.size() / 2), bomb, std::string(" "), std::string()}) {
    const json m = call(*r, "frame.depth", frameParams(sid, 0.0, 64, 48, "16UC1+zstd"), payload);
    EXPECT_EQ(errorOf(m)["class"], "bad_frame") << m.dump();
    EXPECT_EQ(errorOf(m)["data"]["field"], "attachment_bytes") << m.dump();
  }
  const json bomb_reply = call(*r, "frame.depth", frameParams(sid, 0.0, 64, 48, "16UC1+zstd"), bomb);
  EXPECT_NE(errorOf(bomb_reply)["message"].get<std::string>().find("holds 67108864 bytes, expected width x height x 2 = 6144"),
            std::string::npos)
      << bomb_reply.dump();
  EXPECT_TRUE(call(*r, "frame.depth", frameParams(sid, 0.0, 64, 48, "16UC1+zstd"), z).contains("result"));
}

TEST_F(Bandwidth, StatsCountTheSessionsBytesInAndOut) {
  auto r = connect();
  std::vector<json> before;
  const json created = call(*r, "session.create", createParams(2), "", &before);
  const std::string sid = created["result"]["session"];
  // Out so far: the create reply (PROTOCOL.md: replies and notifications of the session).
  size_t out = created.dump().size() + 1, in = 0;
  std::vector<json> lines;
  json m = call(*r, "explore.start", {{"session", sid}}, "", &lines, &in);
  lines.push_back(m);
  m = call(*r, "odometry", {{"session", sid}, {"stamp", 0.0}, {"position", {-2.8, -2.7, 1.0}}, {"yaw", 0.0}}, "", &lines, &in);
  lines.push_back(m);
  m = call(*r, "frame.depth", frameParams(sid, 0.0, 64, 48), fullFrame(64, 48), &lines, &in);
  lines.push_back(m);
  m = call(*r, "frame.depth", frameParams(sid, 0.1, 63, 48), std::string(63 * 48 * 2, '\0'), &lines, &in);  // an error
  lines.push_back(m);
  std::vector<json> late;
  const json stats = call(*r, "stats", {{"session", sid}}, "", &late, &in);  // in: this request too
  for (const json& l : late) lines.push_back(l);  // notifications queued before the stats reply
  for (const json& l : lines) out += l.dump().size() + 1;
  ASSERT_TRUE(stats.contains("result")) << stats.dump();
  EXPECT_EQ(stats["result"]["bytes_in"].get<size_t>(), in);
  EXPECT_EQ(stats["result"]["bytes_out"].get<size_t>(), out);
  EXPECT_GT(in, 6144u);
}

TEST_F(Bandwidth, RecordingsKeepCompressedFramesAndCompressRawOnes) {
  auto r = connect();
  const std::string sid = call(*r, "session.create", createParams(2))["result"]["session"];
  const std::string full = fullFrame(64, 48), z = faep::proto::zstdCompress(full);
  call(*r, "frame.depth", frameParams(sid, 0.0, 64, 48), full);
  call(*r, "frame.depth", frameParams(sid, 0.1, 64, 48, "16UC1+zstd"), z);
  call(*r, "session.close", {{"session", sid}});
  std::ifstream in(dir_ / "rec" / ("session-" + sid + ".ndjson"));
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(json::parse(line)["format"], "faep-recording/2");
  int frames = 0;
  while (std::getline(in, line)) {
    const json rec = json::parse(line);
    if (rec["msg"].value("method", "") != "frame.depth") continue;
    ++frames;
    std::string bytes;
    if (rec["msg"]["params"]["encoding"] == "16UC1") {  // raw: one zstd frame of the bytes sent
      EXPECT_FALSE(rec.contains("attachment_b64"));
      ASSERT_TRUE(faep::proto::base64Decode(rec["attachment_zstd_b64"].get<std::string>(), &bytes));
      std::string back, why;
      ASSERT_TRUE(faep::proto::zstdDecompressExact(bytes, full.size(), &back, &why)) << why;
      EXPECT_EQ(back, full);
    } else {  // already compressed: as it arrived
      EXPECT_FALSE(rec.contains("attachment_zstd_b64"));
      ASSERT_TRUE(faep::proto::base64Decode(rec["attachment_b64"].get<std::string>(), &bytes));
      EXPECT_EQ(bytes, z);
    }
  }
  EXPECT_EQ(frames, 2);
}

// A flight recorded raw replays from the compressed recording to the same trajectories, and the
// recording is a small fraction of the raw stream (the old format stored it in base64, 4/3 of it).
TEST_F(Bandwidth, CompressedRecordingOfAFlightReplays) {
  const auto before = std::filesystem::directory_iterator(dir_ / "rec");
  std::set<std::string> old;
  for (const auto& e : before) old.insert(e.path().string());
  const std::string out = (dir_ / "flight").string();
  ASSERT_EQ(faep::test::runFaep("sim-vehicle --connect 127.0.0.1:" + std::to_string(server_->port()) +
                                " --scene maze --planner classic --seed 1 --compute-time zero --time-limit-s 3 --out " + out)
                .exit_code,
            0);
  std::string rec;
  for (const auto& e : std::filesystem::directory_iterator(dir_ / "rec"))
    if (!old.count(e.path().string())) rec = e.path().string();
  ASSERT_FALSE(rec.empty());
  const json wire = faep::test::readJsonFile(out + "/wire.json");
  EXPECT_EQ(wire["depth_encoding"], "16UC1");
  EXPECT_LT(std::filesystem::file_size(rec) * 10, wire["depth_bytes_sent"].get<size_t>());
  EXPECT_GT(wire["session_stats"]["bytes_in"].get<size_t>(), wire["depth_bytes_sent"].get<size_t>());
  const auto replay = faep::test::runFaep("replay " + rec);
  EXPECT_EQ(replay.exit_code, 0) << replay.output;
  EXPECT_NE(replay.output.find(": match"), std::string::npos) << replay.output;
  EXPECT_EQ(replay.output.find(" 0 recorded trajectories"), std::string::npos) << replay.output;
  // A damaged compressed attachment: exit 2 naming the line and what was wrong.
  std::ifstream in(rec);
  std::ofstream bad(dir_ / "bad.ndjson");
  std::string line;
  bool damaged = false;
  while (std::getline(in, line)) {
    json j = json::parse(line);
    if (!damaged && j.contains("attachment_zstd_b64")) {
      j["attachment_zstd_b64"] = faep::proto::base64Encode("truncated");
      damaged = true;
    }
    bad << j.dump() << "\n";
  }
  bad.close();
  const auto refused = faep::test::runFaep("replay " + (dir_ / "bad.ndjson").string());
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("attachment_zstd_b64: not a zstd frame"), std::string::npos) << refused.output;
}

}  // namespace
