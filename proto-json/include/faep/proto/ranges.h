// The physically meaningful range of every number a client sends (PROTOCOL.md, "Ranges"), readers
// that enforce them with a typed error naming the field, the value and the range, the decoders of
// the streaming messages (odometry, frame.depth, frame.points) and the output cap of `trajectory`.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "faep/proto/messages.h"

namespace faep::proto {

struct Range {
  double lo, hi;
  const char* unit;
};

namespace ranges {
// Stamps: wall-clock (Unix) seconds of live clients, ~1.8e9 in 2026, fit with room to spare.
constexpr Range kStamp{-1e10, 1e10, "s"};
// Exploration box corners (m, world).
constexpr Range kCoordinate{-1e5, 1e5, "m"};
// Points of frame.points (m, world); ends beyond the sensor range are clipped anyway.
constexpr Range kPoint{-1e6, 1e6, "m"};
constexpr Range kVelocity{-100, 100, "m/s"};
constexpr Range kAcceleration{-1000, 1000, "m/s^2"};
constexpr Range kYaw{-1e4, 1e4, "rad"};
constexpr Range kYawRate{-100, 100, "rad/s"};
constexpr Range kFocalLength{1, 1e6, "px"};
constexpr Range kBodyToCameraOffset{-10, 10, "m"};
constexpr Range kSampleRate{0, 1000, "Hz"};
constexpr Range kStatusInterval{0.01, 3600, "s"};
constexpr Range kComputeTime{0, 60, "s"};
// Any vehicle or sensor position, before the session's own reach is known (see reachOf).
constexpr Range kPosition{-2e5, 2e5, "m"};
}  // namespace ranges

// Positions of the vehicle and the sensor must lie within the session's map box grown by this
// much (the longest sensing.max_range_m allowed): farther out nothing could be observed.
constexpr double kReachMarginM = 100.0;
// Samples per `trajectory` notification: (duration_s x sample_rate_hz) + 2 must not exceed this.
constexpr int64_t kMaxTrajectorySamples = 20000;

// The ranges of a request's numbers that do not depend on its session, by method (session.create,
// odometry, frame.depth, frame.points); throws the first violation. Fields that are missing or not
// numbers are left to the method's decoder (which names what is missing or mistyped).
void checkRequestRanges(const json& msg);

// Throws invalid_params "<field><element> = <value> must be in [lo, hi] <unit>" (data: field, value,
// min, max); element names the array element ("[2]"), data.field the array.
void checkRange(double value, const std::string& field, const Range& r, const std::string& element = "");
// A finite number in r.
double getNumberIn(const json& obj, const std::string& where, const char* key, const Range& r);
double getNumberInOr(const json& obj, const std::string& where, const char* key, const Range& r, double fallback);
// Three finite numbers, each in r.
Vec3 getVec3In(const json& obj, const std::string& where, const char* key, const Range& r);
// Throws invalid_params when p is outside reach (per axis, naming the axis and the box).
void checkWithin(const Vec3& p, const Box3& reach, const std::string& field);
// The map box grown by kReachMarginM.
Box3 reachOf(const Box3& map_box);

// odometry params (stamp, position within reach, velocity, acceleration, yaw, yaw_rate).
planner::VehicleState decodeOdometry(const json& params, const Box3& reach);
// odometry's optional trajectory_received: the newest trajectory the vehicle read (id >= 1) and its
// clock when it read it (a stamp). present is false when the field is absent.
struct TrajectoryReceived {
  bool present = false;
  int64_t id = 0;
  double stamp_s = 0.0;
};
TrajectoryReceived decodeTrajectoryReceived(const json& params);

// frame.depth params without the image bytes.
struct DepthFrameHeader {
  double stamp = 0.0;
  Pose T_W_C = Pose::Identity();
  sensing::DepthEncoding encoding = sensing::DepthEncoding::k16UC1;
  int width_px = 0, height_px = 0;
};
DepthFrameHeader decodeDepthHeader(const json& params, const Box3& reach);

// frame.points params: the points from `points` or from the attachment (float32 x, y, z triples).
struct PointsFrame {
  double stamp = 0.0;
  Vec3 origin = Vec3::Zero();
  std::vector<Vec3> points;
};
PointsFrame decodePointsFrame(const json& params, const std::string& attachment, const Box3& reach);

// Stamps of a session must not decrease (PROTOCOL.md, "Ranges"): invalid_params on `field` when
// stamp < last (data: field, value, min = last).
void checkStampOrder(double stamp, double last, const std::string& field = "params.stamp");

// The samples trajectoryToJson emits for this duration and rate (computed in double: no overflow).
double trajectorySampleCount(double duration_s, double sample_rate_hz);
// Throws invalid_params on params.sample_rate_hz when the count exceeds max_samples (data: field,
// duration_s, sample_rate_hz, samples, max_samples).
void checkTrajectorySamples(double duration_s, double sample_rate_hz, int64_t max_samples = kMaxTrajectorySamples);

}  // namespace faep::proto
