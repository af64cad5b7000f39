// faep/1 protocol codec: errors, field readers, poses, cameras, trajectories (messages.h).
#include "faep/proto/messages.h"

#include <cmath>
#include <sstream>

#include "faep/motion/uniform_bspline.h"
#include "faep/proto/ranges.h"

namespace faep::proto {

int errorCode(ErrorClass c) {
  switch (c) {
    case ErrorClass::kParseError: return -32700;
    case ErrorClass::kInvalidRequest: return -32600;
    case ErrorClass::kMethodNotFound: return -32601;
    case ErrorClass::kInvalidParams: return -32602;
    case ErrorClass::kInternalError: return -32603;
    case ErrorClass::kSessionNotFound: return -32001;
    case ErrorClass::kSessionLimit: return -32002;
    case ErrorClass::kLineTooLong: return -32003;
    case ErrorClass::kAttachmentTooLarge: return -32004;
    case ErrorClass::kBadFrame: return -32005;
    case ErrorClass::kBadPose: return -32006;
    case ErrorClass::kInvalidConfig: return -32007;
    case ErrorClass::kWrongState: return -32008;
    case ErrorClass::kUnauthorized: return -32009;
    case ErrorClass::kFramingError: return -32010;
    case ErrorClass::kOverloaded: return -32011;
    case ErrorClass::kRateLimited: return -32012;
    case ErrorClass::kConnectionLimit: return -32013;
    case ErrorClass::kTooManyErrors: return -32014;
  }
  return -32603;
}

const char* errorClassName(ErrorClass c) {
  switch (c) {
    case ErrorClass::kParseError: return "parse_error";
    case ErrorClass::kInvalidRequest: return "invalid_request";
    case ErrorClass::kMethodNotFound: return "method_not_found";
    case ErrorClass::kInvalidParams: return "invalid_params";
    case ErrorClass::kInternalError: return "internal_error";
    case ErrorClass::kSessionNotFound: return "session_not_found";
    case ErrorClass::kSessionLimit: return "session_limit";
    case ErrorClass::kLineTooLong: return "line_too_long";
    case ErrorClass::kAttachmentTooLarge: return "attachment_too_large";
    case ErrorClass::kBadFrame: return "bad_frame";
    case ErrorClass::kBadPose: return "bad_pose";
    case ErrorClass::kInvalidConfig: return "invalid_config";
    case ErrorClass::kWrongState: return "wrong_state";
    case ErrorClass::kUnauthorized: return "unauthorized";
    case ErrorClass::kFramingError: return "framing_error";
    case ErrorClass::kOverloaded: return "overloaded";
    case ErrorClass::kRateLimited: return "rate_limited";
    case ErrorClass::kConnectionLimit: return "connection_limit";
    case ErrorClass::kTooManyErrors: return "too_many_errors";
  }
  return "internal_error";
}

json errorToJson(const Error& e) {
  return {{"code", errorCode(e.cls)}, {"class", errorClassName(e.cls)}, {"message", e.message}, {"data", e.data}};
}

Error makeError(ErrorClass c, const std::string& message, json data) { return Error{c, message, std::move(data)}; }

void fail(ErrorClass c, const std::string& message, json data) { throw ProtocolError(makeError(c, message, std::move(data))); }

namespace {
std::string path(const std::string& where, const char* key) { return where.empty() ? key : where + "." + key; }
const char* typeName(const json& v) { return v.type_name(); }
[[noreturn]] void badField(const std::string& p, const std::string& why) {
  fail(ErrorClass::kInvalidParams, p + ": " + why, {{"field", p}});
}
}  // namespace

bool has(const json& obj, const char* key) { return obj.is_object() && obj.contains(key) && !obj.at(key).is_null(); }

const json& field(const json& obj, const std::string& where, const char* key) {
  if (!obj.is_object()) badField(where, std::string("expected an object, got ") + typeName(obj));
  auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) badField(path(where, key), "missing required field");
  return *it;
}

double getNumber(const json& obj, const std::string& where, const char* key) {
  const json& v = field(obj, where, key);
  if (!v.is_number()) badField(path(where, key), std::string("expected a number, got ") + typeName(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) badField(path(where, key), "must be finite");
  return d;
}

double getNumberOr(const json& obj, const std::string& where, const char* key, double fallback) {
  return has(obj, key) ? getNumber(obj, where, key) : fallback;
}

int64_t getInt(const json& obj, const std::string& where, const char* key, int64_t lo, int64_t hi) {
  const json& v = field(obj, where, key);
  if (!v.is_number_integer()) badField(path(where, key), std::string("expected an integer, got ") + typeName(v));
  // Compared before any narrowing: an unsigned value past INT64_MAX must not wrap into range.
  const bool big = v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(INT64_MAX);
  const int64_t i = big ? 0 : v.get<int64_t>();
  if (big || i < lo || i > hi) {
    std::ostringstream os;
    os << "= " << v.dump() << " must be in [" << lo << ", " << hi << "]";
    fail(ErrorClass::kInvalidParams, path(where, key) + ": " + os.str(),
         {{"field", path(where, key)}, {"value", v}, {"min", lo}, {"max", hi}});
  }
  return i;
}

std::string getString(const json& obj, const std::string& where, const char* key) {
  const json& v = field(obj, where, key);
  if (!v.is_string()) badField(path(where, key), std::string("expected a string, got ") + typeName(v));
  return v.get<std::string>();
}

namespace {
std::vector<double> numberArray(const json& v, const std::string& p, size_t n, ErrorClass nan_class) {
  if (!v.is_array() || v.size() != n)
    badField(p, "expected an array of " + std::to_string(n) + " numbers, got " +
                    (v.is_array() ? "an array of " + std::to_string(v.size()) : std::string(typeName(v))));
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) {
    // NaN and infinities are not JSON; a client that writes them anyway (NaN, null) lands here.
    if (!v[i].is_number()) {
      fail(nan_class, p + "[" + std::to_string(i) + "]: expected a finite number, got " + typeName(v[i]),
           {{"field", p}});
    }
    const double d = v[i].get<double>();
    if (!std::isfinite(d)) fail(nan_class, p + "[" + std::to_string(i) + "]: must be finite", {{"field", p}});
    out.push_back(d);
  }
  return out;
}
}  // namespace

Vec3 getVec3(const json& obj, const std::string& where, const char* key) {
  const auto a = numberArray(field(obj, where, key), path(where, key), 3, ErrorClass::kInvalidParams);
  return Vec3(a[0], a[1], a[2]);
}

Pose getPose(const json& obj, const std::string& where, const char* key) {
  const json& p = field(obj, where, key);
  const std::string pw = path(where, key);
  if (!p.is_object()) badField(pw, std::string("expected an object, got ") + typeName(p));
  Pose T = Pose::Identity();
  const auto pos = numberArray(field(p, pw, "position"), pw + ".position", 3, ErrorClass::kBadPose);
  T.translation() = Vec3(pos[0], pos[1], pos[2]);
  const bool has_q = has(p, "orientation"), has_r = has(p, "rotation");
  if (has_q == has_r) fail(ErrorClass::kInvalidParams, pw + ": exactly one of orientation, rotation is required", {{"field", pw}});
  if (has_q) {
    const auto q = numberArray(p.at("orientation"), pw + ".orientation", 4, ErrorClass::kBadPose);
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::fabs(n - 1.0) > 1e-6) {
      std::ostringstream os;
      os << pw << ".orientation: quaternion [w, x, y, z] must have unit norm (|q| = " << n << ")";
      fail(ErrorClass::kBadPose, os.str(), {{"field", pw + ".orientation"}, {"norm", n}});
    }
    T.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  } else {
    const auto r = numberArray(p.at("rotation"), pw + ".rotation", 9, ErrorClass::kBadPose);
    Eigen::Matrix3d R;
    R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    const double err = (R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (err > 1e-6 || R.determinant() < 0)
      fail(ErrorClass::kBadPose, pw + ".rotation: must be a rotation matrix (orthonormal, det +1), row-major",
           {{"field", pw + ".rotation"}});
    T.linear() = R;
  }
  return T;
}

json poseToJson(const Pose& T, bool as_matrix) {
  const Vec3 t = T.translation();
  json j = {{"position", {t.x(), t.y(), t.z()}}};
  if (as_matrix) {
    const Eigen::Matrix3d R = T.linear();
    j["rotation"] = {R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)};
  } else {
    const Eigen::Quaterniond q(T.linear());
    j["orientation"] = {q.w(), q.x(), q.y(), q.z()};
  }
  return j;
}

sensing::PinholeCamera getCamera(const json& c, const std::string& where) {
  sensing::PinholeCamera cam;
  cam.width_px = static_cast<int>(getInt(c, where, "width", 1, 8192));
  cam.height_px = static_cast<int>(getInt(c, where, "height", 1, 8192));
  cam.fx_px = getNumberIn(c, where, "fx", ranges::kFocalLength);
  cam.fy_px = getNumberIn(c, where, "fy", ranges::kFocalLength);
  cam.cx_px = getNumber(c, where, "cx");
  cam.cy_px = getNumber(c, where, "cy");
  // Named as the request names them (params.camera.cx), not as the configuration does.
  if (!(cam.cx_px >= 0 && cam.cx_px <= cam.width_px))
    fail(ErrorClass::kInvalidParams,
         where + ".cx = " + std::to_string(cam.cx_px) + " must be in [0, " + where + ".width = " + std::to_string(cam.width_px) + "]",
         {{"field", where + ".cx"}, {"value", cam.cx_px}, {"min", 0}, {"max", cam.width_px}});
  if (!(cam.cy_px >= 0 && cam.cy_px <= cam.height_px))
    fail(ErrorClass::kInvalidParams,
         where + ".cy = " + std::to_string(cam.cy_px) + " must be in [0, " + where + ".height = " + std::to_string(cam.height_px) + "]",
         {{"field", where + ".cy"}, {"value", cam.cy_px}, {"min", 0}, {"max", cam.height_px}});
  std::string why;
  if (!cam.IsValid(&why)) fail(ErrorClass::kInvalidParams, where + ": " + why, {{"field", where}});
  return cam;
}

json cameraToJson(const sensing::PinholeCamera& c) {
  return {{"width", c.width_px}, {"height", c.height_px}, {"fx", c.fx_px}, {"fy", c.fy_px}, {"cx", c.cx_px}, {"cy", c.cy_px}};
}

json frameSpecToJson(const sensing::PinholeCamera& camera, int pixel_skip, double rate_hz) {
  json f = cameraToJson(camera.decimatedBy(pixel_skip));
  f["pixel_skip"] = pixel_skip;
  f["rate_hz"] = rate_hz;
  return f;
}

Box3 getBox(const json& obj, const std::string& where, const char* key) {
  const json& b = field(obj, where, key);
  const std::string p = path(where, key);
  Box3 box;
  box.min_m = getVec3(b, p, "min");
  box.max_m = getVec3(b, p, "max");
  if ((box.max_m.array() <= box.min_m.array()).any()) badField(p, "max must exceed min on every axis");
  return box;
}

json boxToJson(const Box3& b) {
  return {{"min", {b.min_m.x(), b.min_m.y(), b.min_m.z()}}, {"max", {b.max_m.x(), b.max_m.y(), b.max_m.z()}}};
}

namespace {
constexpr const char* kB64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
}

bool base64Decode(const std::string& in, std::string* out) {
  static int table[256];
  static bool init = false;
  if (!init) {
    for (int& t : table) t = -1;
    for (int i = 0; i < 64; ++i) table[static_cast<unsigned char>(kB64[i])] = i;
    init = true;
  }
  out->clear();
  out->reserve(in.size() * 3 / 4);
  uint32_t acc = 0;
  int bits = 0;
  size_t i = 0;
  for (; i < in.size(); ++i) {
    const unsigned char c = in[i];
    if (c == '=') break;
    const int v = table[c];
    if (v < 0) return false;
    acc = (acc << 6) | v;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out->push_back(static_cast<char>((acc >> bits) & 0xff));
    }
  }
  for (; i < in.size(); ++i)
    if (in[i] != '=') return false;
  return true;
}

std::string base64Encode(const std::string& in) {
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
    out += kB64[(v >> 18) & 63];
    out += kB64[(v >> 12) & 63];
    out += kB64[(v >> 6) & 63];
    out += kB64[v & 63];
  }
  if (i < in.size()) {
    uint32_t v = uint8_t(in[i]) << 16;
    if (i + 1 < in.size()) v |= uint8_t(in[i + 1]) << 8;
    out += kB64[(v >> 18) & 63];
    out += kB64[(v >> 12) & 63];
    out += i + 1 < in.size() ? kB64[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

json stageTimesToJson(const StageTimes& t) {
  json j = json::object();
  for (const auto& [k, v] : t) j[k] = v;
  return j;
}

json stageStatsToJson(const std::map<std::string, StageStats>& s) {
  json j = json::object();
  for (const auto& [k, v] : s) j[k] = {{"mean_ms", v.mean_ms}, {"p95_ms", v.p95_ms}, {"max_ms", v.max_ms}, {"count", v.count}};
  return j;
}

namespace {
json matrixColumns(const Eigen::MatrixXd& m) {
  json a = json::array();
  for (int c = 0; c < m.cols(); ++c) {
    json col = json::array();
    for (int r = 0; r < m.rows(); ++r) col.push_back(m(r, c));
    a.push_back(col);
  }
  return a;
}
Eigen::MatrixXd columnsToMatrix(const json& a, int rows, const std::string& p) {
  if (!a.is_array()) badField(p, "expected an array");
  Eigen::MatrixXd m(rows, static_cast<int>(a.size()));
  for (size_t c = 0; c < a.size(); ++c) {
    const auto v = numberArray(a[c], p + "[" + std::to_string(c) + "]", rows, ErrorClass::kInvalidParams);
    for (int r = 0; r < rows; ++r) m(r, static_cast<int>(c)) = v[r];
  }
  return m;
}
}  // namespace

json trajectoryToJson(const planner::Trajectory& traj, int64_t id, double activation_s, double sample_rate_hz) {
  json j;
  j["id"] = id;
  j["start_stamp"] = traj.startTimeS();
  j["duration_s"] = traj.durationS();
  j["activation_stamp"] = activation_s;
  if (const auto* b = dynamic_cast<const motion::BsplineTrajectory*>(&traj)) {
    j["kind"] = "bspline";
    j["degree"] = b->position().degree();
    j["knot_span_s"] = b->position().knotSpanS();
    j["position_control_points"] = matrixColumns(b->position().controlPoints());
    if (!b->yaw().empty()) {
      j["yaw_degree"] = b->yaw().degree();
      j["yaw_knot_span_s"] = b->yaw().knotSpanS();
      json yaw = json::array();
      for (int c = 0; c < b->yaw().numControlPoints(); ++c) yaw.push_back(b->yaw().controlPoints()(0, c));
      j["yaw_control_points"] = yaw;
    } else {
      j["yaw_control_points"] = json::array();
    }
  } else {
    j["kind"] = "piecewise";
    j["degree"] = 0;
    j["knot_span_s"] = 0.0;
    j["position_control_points"] = json::array();
    j["yaw_control_points"] = json::array();
    if (const auto* pw = dynamic_cast<const planner::PiecewiseTrajectory*>(&traj)) {
      json segs = json::array();
      for (const auto& s : pw->segments()) {
        json pos = json::array();
        for (int r = 0; r < 3; ++r) pos.push_back({s.pos_coeffs(r, 0), s.pos_coeffs(r, 1), s.pos_coeffs(r, 2), s.pos_coeffs(r, 3)});
        segs.push_back({{"duration_s", s.duration_s},
                        {"position_coeffs", pos},
                        {"yaw_coeffs", {s.yaw_coeffs(0), s.yaw_coeffs(1), s.yaw_coeffs(2), s.yaw_coeffs(3)}}});
      }
      j["segments"] = segs;
    }
  }
  j["sample_rate_hz"] = sample_rate_hz;
  json samples = json::array();
  if (sample_rate_hz > 0) {
    const double dt = 1.0 / sample_rate_hz;
    // Bounded in double before the conversion; callers check the cap first (checkTrajectorySamples),
    // this only keeps a caller that did not from emitting an unbounded line.
    const double count = std::min(trajectorySampleCount(traj.durationS(), sample_rate_hz),
                                  static_cast<double>(kMaxTrajectorySamples));
    const int64_t n = static_cast<int64_t>(count) - 1;
    for (int64_t i = 0; i <= n; ++i) {
      const double t = traj.startTimeS() + std::min(i * dt, traj.durationS());
      const planner::TrajectoryPoint p = traj.sample(t);
      samples.push_back({{"t", t},
                         {"p", {p.p_W.x(), p.p_W.y(), p.p_W.z()}},
                         {"v", {p.v_W.x(), p.v_W.y(), p.v_W.z()}},
                         {"a", {p.a_W.x(), p.a_W.y(), p.a_W.z()}},
                         {"yaw", p.yaw_rad},
                         {"yaw_rate", p.yaw_rate_radps}});
      if (i * dt >= traj.durationS()) break;
    }
  }
  j["samples"] = samples;
  return j;
}

std::shared_ptr<const planner::Trajectory> trajectoryFromJson(const json& j, std::string* why) {
  try {
    const double start = getNumber(j, "params", "start_stamp");
    const std::string kind = has(j, "kind") ? getString(j, "params", "kind") : "bspline";
    if (kind == "bspline") {
      const int degree = static_cast<int>(getInt(j, "params", "degree", 1, 10));
      const double span = getNumber(j, "params", "knot_span_s");
      const Eigen::MatrixXd q = columnsToMatrix(field(j, "params", "position_control_points"), 3, "params.position_control_points");
      // The B-spline's preconditions, checked here: a peer's message must never reach an assert
      // (found by fuzz/fuzz_protocol.cpp).
      if (!(std::isfinite(span) && span > 0)) badField("params.knot_span_s", "must be > 0");
      if (q.cols() <= degree) badField("params.position_control_points", "needs more control points than the degree");
      motion::UniformBspline pos(q, degree, span), yaw;
      const json& y = field(j, "params", "yaw_control_points");
      if (y.is_array() && !y.empty()) {
        Eigen::MatrixXd qy(1, static_cast<int>(y.size()));
        for (size_t i = 0; i < y.size(); ++i) {
          if (!y[i].is_number()) badField("params.yaw_control_points", "expected numbers");
          qy(0, static_cast<int>(i)) = y[i].get<double>();
        }
        const int yaw_degree = static_cast<int>(getInt(j, "params", "yaw_degree", 0, 10));
        const double yaw_span = getNumber(j, "params", "yaw_knot_span_s");
        if (!(std::isfinite(yaw_span) && yaw_span > 0)) badField("params.yaw_knot_span_s", "must be > 0");
        if (qy.cols() <= yaw_degree) badField("params.yaw_control_points", "needs more control points than yaw_degree");
        yaw = motion::UniformBspline(qy, yaw_degree, yaw_span);
      }
      return std::make_shared<motion::BsplineTrajectory>(pos, yaw, start);
    }
    if (!has(j, "segments")) {
      if (why) *why = "piecewise trajectory without segments: evaluate its samples instead";
      return nullptr;
    }
    auto traj = std::make_shared<planner::PiecewiseTrajectory>(start);
    const json& segments = j.at("segments");
    if (!segments.is_array()) badField("params.segments", "expected an array of segments");
    // Exact shapes before any element access: a const json operator[] past the end is undefined
    // (found by fuzz/fuzz_protocol.cpp: a segment with two position rows).
    auto numbers = [](const json& a, size_t n, const char* what) {
      if (!a.is_array() || a.size() != n) badField(std::string("params.segments[].") + what, "expected " + std::to_string(n) + " numbers");
      for (const json& v : a)
        if (!v.is_number()) badField(std::string("params.segments[].") + what, "expected numbers");
    };
    for (const json& s : segments) {
      if (!s.is_object()) badField("params.segments", "expected objects");
      planner::PiecewiseTrajectory::Segment seg;
      seg.duration_s = s.at("duration_s").get<double>();
      if (!(std::isfinite(seg.duration_s) && seg.duration_s >= 0)) badField("params.segments", "duration_s must be >= 0");
      const json& pos = s.at("position_coeffs");
      if (!pos.is_array() || pos.size() != 3) badField("params.segments[].position_coeffs", "expected 3 rows (x, y, z) of 4 numbers");
      for (int r = 0; r < 3; ++r) {
        numbers(pos[r], 4, "position_coeffs[]");
        for (int c = 0; c < 4; ++c) seg.pos_coeffs(r, c) = pos[r][c].get<double>();
      }
      const json& yaw = s.at("yaw_coeffs");
      numbers(yaw, 4, "yaw_coeffs");
      for (int c = 0; c < 4; ++c) seg.yaw_coeffs(c) = yaw[c].get<double>();
      traj->addSegment(seg);
    }
    return traj;
  } catch (const ProtocolError& e) {
    if (why) *why = e.error.message;
  } catch (const std::exception& e) {
    if (why) *why = e.what();
  }
  return nullptr;
}

}  // namespace faep::proto
