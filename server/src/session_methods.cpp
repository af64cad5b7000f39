// The methods of one session (dispatch.h's sessionMethods): close, odometry, frames, explore,
// map, frontiers, stats; each posts its work to the session's threads. Not here: sockets, routing.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "dispatch.h"
#include "faep/proto/config_json.h"
#include "faep/proto/depth_codec.h"
#include "faep/proto/ranges.h"
#include "server_impl.h"
#include "session_modes.h"
#include "wire.h"

namespace faep::server {

using proto::ErrorClass;
using proto::json;

namespace {

// Stamps of a session must not decrease (equal is fine: odometry, then the frame of that stamp).
void onClose(Connection& c, const std::shared_ptr<Session>& s, const Request& req) {
  const json& id = req.id;
  const bool has_id = req.has_id;
  c.sessions().erase(std::remove(c.sessions().begin(), c.sessions().end(), s), c.sessions().end());
  c.reply(s, id, has_id, {{"session", s->id}, {"closed", true}});
  c.server().closeSession(s->id, "session.close");
}

void onOdometry(Connection& c, const std::shared_ptr<Session>& s, const Request& req) {
  auto self = c.shared_from_this();
  const json& id = req.id;
  const bool has_id = req.has_id;
  const json& params = req.params;
  const planner::VehicleState st = proto::decodeOdometry(params, s->reach);
  const proto::TrajectoryReceived got = proto::decodeTrajectoryReceived(params);
  if (got.present && s->delivery) {
    // Only ids this session sent (lockstep sessions validate the field and ignore it).
    std::lock_guard<std::mutex> lock(s->shared_mu);
    if (got.id >= s->next_traj_id)
      proto::fail(ErrorClass::kInvalidParams,
                  "params.trajectory_received.id = " + std::to_string(got.id) + ": session " + s->id +
                      (s->next_traj_id == 1 ? " has sent no trajectory yet"
                                            : " has sent trajectories 1 to " + std::to_string(s->next_traj_id - 1)),
                  {{"field", "params.trajectory_received.id"}, {"value", got.id}, {"max", s->next_traj_id - 1}});
  }
  s->acceptStamp(st.t_s);
  // The live clock runs from when the odometry arrived, not from when the worker got to it.
  const auto arrived = std::chrono::steady_clock::now();
  s->post([self, s, st, got, id, has_id, arrived] {
    if (s->ingest) {
      std::lock_guard<std::mutex> lock(s->shared_mu);
      s->odom = st;  // the planner thread takes it at its next round
      s->have_odom = true;
      s->odom_wall = arrived;
      if (got.present) s->delivery->received(got.id, got.stamp_s);
    } else {
      s->planning->setState(st);
      s->have_odom = true;
      s->odom_wall = arrived;
    }
    s->dirty = true;
    self->reply(s, id, has_id, {{"stamp", st.t_s}});
  });
}

void onFrameDepth(Connection& c, const std::shared_ptr<Session>& s, const Request& req) {
  auto self = c.shared_from_this();
  const json& id = req.id;
  const bool has_id = req.has_id;
  const json& params = req.params;
  std::string& attachment = req.attachment;
  const double stamp = proto::getNumber(params, "params", "stamp");
  const Pose T_W_C = proto::getPose(params, "params", "pose");
  const std::string enc = proto::getString(params, "params", "encoding");
  sensing::DepthImage img;
  proto::DepthWireEncoding wire;
  if (!proto::parseDepthEncoding(enc, &wire))
    proto::fail(ErrorClass::kBadFrame,
                "params.encoding: must be \"16UC1\", \"32FC1\", \"16UC1+zstd\" or \"32FC1+zstd\", got \"" + enc + "\"",
                {{"field", "params.encoding"}});
  img.encoding = wire.pixels;
  img.width_px = static_cast<int>(proto::getInt(params, "params", "width", 1, 8192));
  img.height_px = static_cast<int>(proto::getInt(params, "params", "height", 1, 8192));
  // The session camera's size, or the decimated frame of session.create's result.frame.
  const auto& cam = s->planning->config().camera;
  const int skip = s->planning->config().sensing.pixel_skip;
  const auto dec = cam.decimatedBy(skip);
  if (!(img.width_px == cam.width_px && img.height_px == cam.height_px) &&
      !(img.width_px == dec.width_px && img.height_px == dec.height_px))
    proto::fail(ErrorClass::kBadFrame,
                "params.width x params.height = " + std::to_string(img.width_px) + " x " + std::to_string(img.height_px) +
                    " does not match the session camera " + std::to_string(cam.width_px) + " x " + std::to_string(cam.height_px) +
                    " nor its frame decimated by pixel_skip " + std::to_string(skip) + " (result.frame of session.create) " +
                    std::to_string(dec.width_px) + " x " + std::to_string(dec.height_px),
                {{"field", img.width_px != cam.width_px && img.width_px != dec.width_px ? "params.width" : "params.height"},
                 {"got", {img.width_px, img.height_px}},
                 {"expected", {{cam.width_px, cam.height_px}, {dec.width_px, dec.height_px}}}});
  std::string bytes;
  if (proto::has(params, "data")) {
    if (!params["data"].is_string() || !proto::base64Decode(params["data"].get<std::string>(), &bytes))
      proto::fail(ErrorClass::kBadFrame, "params.data: expected base64 text", {{"field", "params.data"}});
  } else {
    bytes.swap(attachment);
  }
  const size_t expect = static_cast<size_t>(img.width_px) * img.height_px * img.bytesPerPixel();
  const char* data_field = proto::has(params, "data") ? "params.data" : "attachment_bytes";
  Stopwatch decode_sw;  // the reply's stage_ms.decode: zstd decoding, or the raw bytes' copy
  if (wire.zstd) {
    std::string why;
    if (!proto::decodeDepth(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), wire, &img, &why))
      proto::fail(ErrorClass::kBadFrame, std::string(data_field) + ": " + why, {{"field", data_field}});
  } else if (bytes.size() != expect)
    proto::fail(ErrorClass::kBadFrame,
                "image data is " + std::to_string(bytes.size()) + " bytes; " + std::to_string(img.width_px) + " x " +
                    std::to_string(img.height_px) + " " + enc + " needs " + std::to_string(expect),
                {{"field", data_field}, {"expected_bytes", expect}, {"got_bytes", bytes.size()}});
  proto::checkWithin(T_W_C.translation(), s->reach, "params.pose.position");
  s->acceptStamp(stamp);
  if (!wire.zstd) img.data.assign(bytes.begin(), bytes.end());
  const double decode_ms = decode_sw.elapsedMs();
  s->post([self, s, stamp, T_W_C, img = std::move(img), id, has_id, decode_ms]() mutable {
    service::FrameUpdate u = s->ingest ? s->ingest->integrateDepth(img, T_W_C) : s->planning->integrateDepth(img, T_W_C);
    u.stage_ms["decode"] = decode_ms;
    if (s->ingest) return afterLiveFrame(*self, s, stamp, u, id, has_id);
    afterFrame(*self, s, stamp, u, id, has_id);
  });
}

void onFramePoints(Connection& c, const std::shared_ptr<Session>& s, const Request& req) {
  auto self = c.shared_from_this();
  const json& id = req.id;
  const bool has_id = req.has_id;
  const json& params = req.params;
  std::string& attachment = req.attachment;
  const double stamp = proto::getNumber(params, "params", "stamp");
  const Vec3 origin = proto::getVec3(params, "params", "origin");
  std::vector<Vec3> pts;
  if (proto::has(params, "points")) {
    const json& p = params["points"];
    if (!p.is_array()) proto::fail(ErrorClass::kInvalidParams, "params.points: expected an array of [x, y, z]", {{"field", "params.points"}});
    pts.reserve(p.size());
    for (size_t i = 0; i < p.size(); ++i) {
      if (!p[i].is_array() || p[i].size() != 3 || !p[i][0].is_number() || !p[i][1].is_number() || !p[i][2].is_number())
        proto::fail(ErrorClass::kInvalidParams, "params.points[" + std::to_string(i) + "]: expected [x, y, z]",
                    {{"field", "params.points"}});
      pts.emplace_back(p[i][0].get<double>(), p[i][1].get<double>(), p[i][2].get<double>());
    }
  } else {
    if (attachment.size() % 12 != 0)
      proto::fail(ErrorClass::kBadFrame, "attachment of " + std::to_string(attachment.size()) +
                                             " bytes is not a whole number of float32 x, y, z triples (12 bytes)",
                  {{"field", "attachment_bytes"}});
    const size_t n = attachment.size() / 12;
    pts.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      float f[3];
      std::memcpy(f, attachment.data() + 12 * i, 12);
      pts.emplace_back(f[0], f[1], f[2]);
    }
  }
  for (const Vec3& p : pts)
    if (!p.allFinite()) proto::fail(ErrorClass::kBadFrame, "params.points: every coordinate must be finite", {{"field", "params.points"}});
  proto::checkWithin(origin, s->reach, "params.origin");
  s->acceptStamp(stamp);
  s->post([self, s, stamp, origin, pts = std::move(pts), id, has_id] {
    if (s->ingest) return afterLiveFrame(*self, s, stamp, s->ingest->integratePoints(pts, origin), id, has_id);
    const service::FrameUpdate u = s->planning->integratePoints(pts, origin);
    afterFrame(*self, s, stamp, u, id, has_id);
  });
}

void onExplore(Connection& c, const std::shared_ptr<Session>& s, const Request& req) {
  auto self = c.shared_from_this();
  const json& id = req.id;
  const bool has_id = req.has_id;
  const bool start = req.method == "explore.start";
  s->post([self, s, start, id, has_id] {
    {
      std::lock_guard<std::mutex> lock(s->shared_mu);
      if (start && s->finished) {
        self->send(errorReply(id, proto::makeError(ErrorClass::kWrongState, "exploration already finished: " + s->termination)),
                   "", false, s);
        return;
      }
      s->exploring = start;
      s->exploring_flag = start;
      s->dirty = true;
      self->reply(s, id, has_id, {{"state", stateName(*s)}});
      sendStatus(*self, s, s->last_stamp);
    }
    // As in lockstep, the first policy step comes with the next frame (not here, on a map
    // that may still be empty: that would end the exploration as no_frontier at once).
  });
}

void onMapGet(Connection& c, const std::shared_ptr<Session>& s, const Request& req) {
  auto self = c.shared_from_this();
  const json& id = req.id;
  const bool has_id = req.has_id;
  const json& params = req.params;
  const bool b64 = proto::has(params, "encoding") && proto::getString(params, "params", "encoding") == "base64";
  s->post([self, s, id, has_id, b64] {
    // In memory: no file anywhere.
    std::string why;
    std::ostringstream out;
    const map::OccupancyMap& m = s->ingest ? s->ingest->map() : s->planning->map();
    const std::string bytes = m.writeBt(out, &why) ? out.str() : std::string();
    if (bytes.empty()) {
      self->send(errorReply(id, proto::makeError(ErrorClass::kInternalError, "map export failed: " + why)), "", false, s);
      return;
    }
    json r = {{"format", "octomap-bt"}, {"bytes", bytes.size()}, {"resolution_m", m.resolution()},
              {"explored_volume_m3", m.exploredVolumeM3()}};
    if (b64) {
      r["data"] = proto::base64Encode(bytes);
      self->reply(s, id, has_id, r);
    } else {
      self->reply(s, id, has_id, r, bytes);
    }
  });
}

void onFrontiersGet(Connection& c, const std::shared_ptr<Session>& s, const Request& req) {
  auto self = c.shared_from_this();
  const json& id = req.id;
  const bool has_id = req.has_id;
  auto answer = [self, s, id, has_id] {
    if (s->ingest) handOverLive(s);  // live: every frame sent before the query counts
    json clusters = json::array();
    for (const auto& f : s->planning->planner().frontiers().frontiers()) {
      json vps = json::array();
      for (size_t i = 0; i < f.viewpoints.size() && i < 5; ++i)
        vps.push_back({{"position", {f.viewpoints[i].p_W.x(), f.viewpoints[i].p_W.y(), f.viewpoints[i].p_W.z()}},
                       {"yaw", f.viewpoints[i].yaw_rad},
                       {"visible_cells", f.viewpoints[i].visible_cells}});
      clusters.push_back({{"uid", f.uid}, {"cell_count", f.cells.size()},
                          {"mean", {f.mean_W.x(), f.mean_W.y(), f.mean_W.z()}}, {"box", proto::boxToJson(f.box_W)},
                          {"viewpoints", vps}});
    }
    self->reply(s, id, has_id, {{"clusters", clusters}, {"frontier_count", s->planning->planner().frontierCount()}});
  };
  // Live: the worker forwards the query to the planner thread, which owns the frontiers.
  if (s->ingest) s->post([s, answer] { s->postPlanner(answer); });
  else s->post(answer);
}

// stats' delivery (live): the charged delivery time and the vehicle's trajectory_received reports.
json deliveryJson(Session& s) {
  std::lock_guard<std::mutex> lock(s.shared_mu);
  const service::DeliveryEstimator& d = *s.delivery;
  return {{"delivery_s", d.deliveryS()}, {"lag_max_s", d.lagMaxS()}, {"reports", d.reports()},
          {"late_arrivals", d.lateArrivals()}};
}

void onSessionStats(Connection& c, const std::shared_ptr<Session>& s, const Request& req) {
  auto self = c.shared_from_this();
  const json& id = req.id;
  const bool has_id = req.has_id;
  s->post([self, s, id, has_id] {
    if (!s->ingest) {
      const auto& p = *s->planning;
      self->reply(s, id, has_id,
                  {{"session", s->id}, {"frames", p.framesIntegrated()}, {"replans", p.replans()},
                   {"plan_failures", p.planFailures()}, {"explored_volume_m3", p.map().exploredVolumeM3()},
                   {"frontier_count", p.planner().frontierCount()}, {"queue_depth", s->queueDepth()},
                   {"late_plans", p.latePlans()}, {"handover_max", proto::handoverMaxToJson(p.handoverMax())},
                   {"bytes_in", s->bytes_in.load()}, {"bytes_out", s->bytes_out.load()},
                   {"stage_ms", proto::stageStatsToJson(p.timings().summary())}});
      return;
    }
    // Live: the ingesting side's numbers now (every frame sent before stats is fused), the
    // planner's after it took those frames over.
    const int frames = s->ingest->frames();
    const size_t queue_depth = s->queueDepth();
    auto stages = s->ingest->timings().summary();
    s->postPlanner([self, s, id, has_id, frames, queue_depth, stages]() mutable {
      handOverLive(s);
      const auto& p = *s->planning;
      for (const auto& [stage, st] : p.timings().summary()) stages[stage] = st;
      self->reply(s, id, has_id,
                  {{"session", s->id}, {"frames", frames}, {"planner_frames", p.framesIntegrated()},
                   {"replans", p.replans()}, {"plan_failures", p.planFailures()},
                   {"explored_volume_m3", p.map().exploredVolumeM3()}, {"frontier_count", p.planner().frontierCount()},
                   {"queue_depth", queue_depth}, {"late_plans", p.latePlans()},
                   {"handover_max", proto::handoverMaxToJson(p.handoverMax())}, {"delivery", deliveryJson(*s)},
                   {"bytes_in", s->bytes_in.load()}, {"bytes_out", s->bytes_out.load()},
                   {"stage_ms", proto::stageStatsToJson(stages)}});
    });
  });
}

// faep/1.1: the newest trajectory sent (the one flown, or the one taking over at its
// activation_stamp), so that a client that lost it in a disconnect can fly on; null before any.
void onTrajectoryCurrent(Connection& c, const std::shared_ptr<Session>& s, const Request& req) {
  auto self = c.shared_from_this();
  const json& id = req.id;
  const bool has_id = req.has_id;
  s->post([self, s, id, has_id] {
    json t;
    {
      std::lock_guard<std::mutex> lock(s->shared_mu);
      t = s->last_trajectory;
    }
    self->reply(s, id, has_id, {{"session", s->id}, {"trajectory", t}});
  });
}

}  // namespace

const std::map<std::string, SessionMethod>& sessionMethods() {
  static const std::map<std::string, SessionMethod> kMethods = {
      {"session.close", onClose}, {"odometry", onOdometry},       {"frame.depth", onFrameDepth},
      {"frame.points", onFramePoints}, {"explore.start", onExplore}, {"explore.stop", onExplore},
      {"map.get", onMapGet},          {"frontiers.get", onFrontiersGet}, {"stats", onSessionStats},
      {"trajectory.current", onTrajectoryCurrent}};
  return kMethods;
}

}  // namespace faep::server
