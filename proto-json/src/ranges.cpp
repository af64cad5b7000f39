// Range-checked readers, the streaming-message decoders and the trajectory output cap (ranges.h).
#include "faep/proto/ranges.h"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace faep::proto {
namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

std::string path(const std::string& where, const char* key) { return where.empty() ? key : where + "." + key; }

}  // namespace

void checkRange(double value, const std::string& field, const Range& r, const std::string& element) {
  if (std::isfinite(value) && value >= r.lo && value <= r.hi) return;
  fail(ErrorClass::kInvalidParams,
       field + element + " = " + num(value) + " must be in [" + num(r.lo) + ", " + num(r.hi) + "] " + r.unit,
       {{"field", field}, {"value", std::isfinite(value) ? json(value) : json()}, {"min", r.lo}, {"max", r.hi}});
}

double getNumberIn(const json& obj, const std::string& where, const char* key, const Range& r) {
  const double v = getNumber(obj, where, key);
  checkRange(v, path(where, key), r);
  return v;
}

double getNumberInOr(const json& obj, const std::string& where, const char* key, const Range& r, double fallback) {
  return has(obj, key) ? getNumberIn(obj, where, key, r) : fallback;
}

Vec3 getVec3In(const json& obj, const std::string& where, const char* key, const Range& r) {
  const Vec3 v = getVec3(obj, where, key);
  for (int k = 0; k < 3; ++k) checkRange(v[k], path(where, key), r, "[" + std::to_string(k) + "]");
  return v;
}

void checkWithin(const Vec3& p, const Box3& reach, const std::string& field) {
  for (int k = 0; k < 3; ++k) {
    if (p[k] >= reach.min_m[k] && p[k] <= reach.max_m[k]) continue;
    fail(ErrorClass::kInvalidParams,
         field + "[" + std::to_string(k) + "] = " + num(p[k]) + " must be in [" + num(reach.min_m[k]) + ", " +
             num(reach.max_m[k]) + "] m (the session's map box grown by " + num(kReachMarginM) + " m)",
         {{"field", field}, {"value", p[k]}, {"min", reach.min_m[k]}, {"max", reach.max_m[k]}});
  }
}

Box3 reachOf(const Box3& map_box) {
  Box3 b = map_box;
  b.min_m -= Vec3::Constant(kReachMarginM);
  b.max_m += Vec3::Constant(kReachMarginM);
  return b;
}

namespace {

// Checks obj[key] against r when it is a number, and each number of an array when it is one.
void checkIfNumber(const json& obj, const std::string& where, const char* key, const Range& r) {
  if (!obj.is_object()) return;
  const auto it = obj.find(key);
  if (it == obj.end()) return;
  const std::string p = path(where, key);
  if (it->is_number()) return checkRange(it->get<double>(), p, r);
  if (!it->is_array()) return;
  for (size_t i = 0; i < it->size(); ++i)
    if ((*it)[i].is_number()) checkRange((*it)[i].get<double>(), p, r, "[" + std::to_string(i) + "]");
}

}  // namespace

void checkRequestRanges(const json& msg) {
  if (!msg.is_object() || !msg.contains("params") || !msg["params"].is_object()) return;
  const auto m = msg.find("method");
  if (m == msg.end() || !m->is_string()) return;
  const std::string& method = m->get_ref<const std::string&>();
  const json& p = msg["params"];
  if (method == "odometry") {
    checkIfNumber(p, "params", "stamp", ranges::kStamp);
    checkIfNumber(p, "params", "position", ranges::kPosition);
    checkIfNumber(p, "params", "velocity", ranges::kVelocity);
    checkIfNumber(p, "params", "acceleration", ranges::kAcceleration);
    checkIfNumber(p, "params", "yaw", ranges::kYaw);
    checkIfNumber(p, "params", "yaw_rate", ranges::kYawRate);
  } else if (method == "frame.depth") {
    checkIfNumber(p, "params", "stamp", ranges::kStamp);
    if (p.contains("pose")) checkIfNumber(p["pose"], "params.pose", "position", ranges::kPosition);
  } else if (method == "frame.points") {
    checkIfNumber(p, "params", "stamp", ranges::kStamp);
    checkIfNumber(p, "params", "origin", ranges::kPosition);
    if (p.contains("points") && p["points"].is_array()) {
      const json& pts = p["points"];
      for (size_t i = 0; i < pts.size(); ++i) {
        if (!pts[i].is_array()) continue;
        for (size_t k = 0; k < pts[i].size(); ++k)
          if (pts[i][k].is_number())
            checkRange(pts[i][k].get<double>(), "params.points", ranges::kPoint,
                     "[" + std::to_string(i) + "][" + std::to_string(k) + "]");
      }
    }
  } else if (method == "session.create") {
    checkIfNumber(p, "params", "sample_rate_hz", ranges::kSampleRate);
    checkIfNumber(p, "params", "status_interval_s", ranges::kStatusInterval);
    checkIfNumber(p, "params", "compute_time", ranges::kComputeTime);
    if (p.contains("exploration_box")) {
      checkIfNumber(p["exploration_box"], "params.exploration_box", "min", ranges::kCoordinate);
      checkIfNumber(p["exploration_box"], "params.exploration_box", "max", ranges::kCoordinate);
    }
    if (p.contains("body_to_camera"))
      checkIfNumber(p["body_to_camera"], "params.body_to_camera", "position", ranges::kBodyToCameraOffset);
    if (p.contains("camera")) {
      checkIfNumber(p["camera"], "params.camera", "fx", ranges::kFocalLength);
      checkIfNumber(p["camera"], "params.camera", "fy", ranges::kFocalLength);
    }
  }
}

planner::VehicleState decodeOdometry(const json& params, const Box3& reach) {
  planner::VehicleState st;
  st.t_s = getNumberIn(params, "params", "stamp", ranges::kStamp);
  st.p_W = getVec3(params, "params", "position");
  checkWithin(st.p_W, reach, "params.position");
  st.v_W = has(params, "velocity") ? getVec3In(params, "params", "velocity", ranges::kVelocity) : Vec3::Zero();
  st.a_W = has(params, "acceleration") ? getVec3In(params, "params", "acceleration", ranges::kAcceleration) : Vec3::Zero();
  st.yaw_rad = getNumberIn(params, "params", "yaw", ranges::kYaw);
  st.yaw_rate_radps = getNumberInOr(params, "params", "yaw_rate", ranges::kYawRate, 0.0);
  return st;
}

TrajectoryReceived decodeTrajectoryReceived(const json& params) {
  TrajectoryReceived r;
  if (!has(params, "trajectory_received")) return r;
  const json& v = params["trajectory_received"];
  if (!v.is_object())
    fail(ErrorClass::kInvalidParams, "params.trajectory_received: expected an object {id, stamp}",
         {{"field", "params.trajectory_received"}});
  r.present = true;
  r.id = getInt(v, "params.trajectory_received", "id", 1, INT64_MAX);
  r.stamp_s = getNumberIn(v, "params.trajectory_received", "stamp", ranges::kStamp);
  return r;
}

DepthFrameHeader decodeDepthHeader(const json& params, const Box3& reach) {
  DepthFrameHeader h;
  h.stamp = getNumberIn(params, "params", "stamp", ranges::kStamp);
  h.T_W_C = getPose(params, "params", "pose");
  checkWithin(h.T_W_C.translation(), reach, "params.pose.position");
  const std::string enc = getString(params, "params", "encoding");
  if (enc == "16UC1") h.encoding = sensing::DepthEncoding::k16UC1;
  else if (enc == "32FC1") h.encoding = sensing::DepthEncoding::k32FC1;
  else
    fail(ErrorClass::kBadFrame, "params.encoding: must be \"16UC1\" or \"32FC1\", got \"" + enc.substr(0, 64) + "\"",
         {{"field", "params.encoding"}});
  h.width_px = static_cast<int>(getInt(params, "params", "width", 1, 8192));
  h.height_px = static_cast<int>(getInt(params, "params", "height", 1, 8192));
  return h;
}

PointsFrame decodePointsFrame(const json& params, const std::string& attachment, const Box3& reach) {
  PointsFrame f;
  f.stamp = getNumberIn(params, "params", "stamp", ranges::kStamp);
  f.origin = getVec3(params, "params", "origin");
  checkWithin(f.origin, reach, "params.origin");
  auto check = [](const Vec3& p, size_t i) {
    if (!p.allFinite())
      fail(ErrorClass::kBadFrame, "params.points[" + std::to_string(i) + "]: every coordinate must be finite",
           {{"field", "params.points"}});
    for (int k = 0; k < 3; ++k)
      checkRange(p[k], "params.points", ranges::kPoint, "[" + std::to_string(i) + "][" + std::to_string(k) + "]");
  };
  if (has(params, "points")) {
    const json& p = params["points"];
    if (!p.is_array()) fail(ErrorClass::kInvalidParams, "params.points: expected an array of [x, y, z]", {{"field", "params.points"}});
    f.points.reserve(p.size());
    for (size_t i = 0; i < p.size(); ++i) {
      if (!p[i].is_array() || p[i].size() != 3 || !p[i][0].is_number() || !p[i][1].is_number() || !p[i][2].is_number())
        fail(ErrorClass::kInvalidParams, "params.points[" + std::to_string(i) + "]: expected [x, y, z]", {{"field", "params.points"}});
      f.points.emplace_back(p[i][0].get<double>(), p[i][1].get<double>(), p[i][2].get<double>());
      check(f.points.back(), i);
    }
    return f;
  }
  if (attachment.size() % 12 != 0)
    fail(ErrorClass::kBadFrame,
         "attachment of " + std::to_string(attachment.size()) + " bytes is not a whole number of float32 x, y, z triples (12 bytes)",
         {{"field", "attachment_bytes"}});
  const size_t n = attachment.size() / 12;
  f.points.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    float xyz[3];
    std::memcpy(xyz, attachment.data() + 12 * i, 12);
    f.points.emplace_back(xyz[0], xyz[1], xyz[2]);
    check(f.points.back(), i);
  }
  return f;
}

void checkStampOrder(double stamp, double last, const std::string& field) {
  if (stamp >= last) return;
  fail(ErrorClass::kInvalidParams,
       field + " = " + num(stamp) + " is earlier than the session's last stamp " + num(last) +
           " (stamps must not decrease)",
       {{"field", field}, {"value", stamp}, {"min", last}});
}

double trajectorySampleCount(double duration_s, double sample_rate_hz) {
  if (!(sample_rate_hz > 0)) return 0.0;
  if (!(duration_s >= 0) || !std::isfinite(duration_s)) return HUGE_VAL;
  return std::floor(duration_s / (1.0 / sample_rate_hz) + 1e-9) + 2.0;  // as trajectoryToJson steps
}

void checkTrajectorySamples(double duration_s, double sample_rate_hz, int64_t max_samples) {
  const double n = trajectorySampleCount(duration_s, sample_rate_hz);
  if (n <= static_cast<double>(max_samples)) return;
  fail(ErrorClass::kInvalidParams,
       "params.sample_rate_hz: a trajectory of " + num(duration_s) + " s at " + num(sample_rate_hz) + " Hz would carry " +
           num(n) + " samples, more than " + std::to_string(max_samples) +
           "; the plan was not sent (lower sample_rate_hz, or 0 for no samples)",
       {{"field", "params.sample_rate_hz"}, {"duration_s", std::isfinite(duration_s) ? json(duration_s) : json()},
        {"sample_rate_hz", sample_rate_hz}, {"samples", std::isfinite(n) ? json(n) : json()}, {"max_samples", max_samples}});
}

}  // namespace faep::proto
