// The faep/1 wire protocol (proto-json/PROTOCOL.md, schemas/v1): typed errors, field readers that
// say which field was wrong and why, and the JSON <-> core conversions of its messages.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "faep/common/timing.h"
#include "faep/common/types.h"
#include "faep/planner/planner.h"
#include "faep/planner/trajectory.h"
#include "faep/sensing/camera.h"

namespace faep::proto {

using json = nlohmann::json;

// JSON-RPC 2.0 codes plus a stable class name (PROTOCOL.md, "Errors").
enum class ErrorClass {
  kParseError,          // -32700 malformed JSON
  kInvalidRequest,      // -32600 not an object / no method / bad id
  kMethodNotFound,      // -32601
  kInvalidParams,       // -32602 missing or mistyped field, value out of range
  kInternalError,       // -32603
  kSessionNotFound,     // -32001
  kSessionLimit,        // -32002
  kLineTooLong,         // -32003
  kAttachmentTooLarge,  // -32004
  kBadFrame,            // -32005 image size / data length mismatch, bad encoding
  kBadPose,             // -32006 NaN, non-unit quaternion, non-orthonormal rotation
  kInvalidConfig,       // -32007 configuration override rejected
  kWrongState,          // -32008 e.g. exploring without a session, hello twice
  kUnauthorized,        // -32009 token missing or wrong
  kFramingError,        // -32010 framing cannot be recovered: the connection is closed
  kOverloaded,          // -32011 outgoing queue full: the connection is closed
  kRateLimited,         // -32012 request rate over --max-request-rate: the message was dropped
  kConnectionLimit,     // -32013 --max-connections reached: final line, connection closed
  kTooManyErrors,       // -32014 --max-consecutive-errors refused messages in a row: final line, closed
};

struct Error {
  ErrorClass cls = ErrorClass::kInternalError;
  std::string message;
  json data = json::object();
};

int errorCode(ErrorClass c);
const char* errorClassName(ErrorClass c);
json errorToJson(const Error& e);
Error makeError(ErrorClass c, const std::string& message, json data = json::object());

// Thrown by the field readers; caught at the message boundary and answered as a typed error.
struct ProtocolError : std::exception {
  explicit ProtocolError(Error e) : error(std::move(e)) {}
  const char* what() const noexcept override { return error.message.c_str(); }
  Error error;
};
[[noreturn]] void fail(ErrorClass c, const std::string& message, json data = json::object());

// Field readers: `where` is the path of the object ("params", "params.pose"); the error names
// where.key and what was expected.
const json& field(const json& obj, const std::string& where, const char* key);
bool has(const json& obj, const char* key);
double getNumber(const json& obj, const std::string& where, const char* key);
double getNumberOr(const json& obj, const std::string& where, const char* key, double fallback);
int64_t getInt(const json& obj, const std::string& where, const char* key, int64_t lo, int64_t hi);
std::string getString(const json& obj, const std::string& where, const char* key);
Vec3 getVec3(const json& obj, const std::string& where, const char* key);

// Pose {position: [x,y,z], orientation: [w,x,y,z]} (unit quaternion within 1e-6) or
// {position, rotation: [9 numbers, row-major]} (orthonormal within 1e-6, det +1; lossless).
Pose getPose(const json& obj, const std::string& where, const char* key);
json poseToJson(const Pose& T, bool as_matrix);

sensing::PinholeCamera getCamera(const json& obj, const std::string& where);
json cameraToJson(const sensing::PinholeCamera& c);
// The frame a session needs (session.create's result.frame): the camera decimated by pixel_skip
// (PinholeCamera::decimatedBy), pixel_skip and the frame rate the configuration assumes.
json frameSpecToJson(const sensing::PinholeCamera& camera, int pixel_skip, double rate_hz);
Box3 getBox(const json& obj, const std::string& where, const char* key);
json boxToJson(const Box3& b);

// Decodes standard base64 (padding optional); false on a bad character.
bool base64Decode(const std::string& in, std::string* out);
std::string base64Encode(const std::string& in);

json stageTimesToJson(const StageTimes& t);
json stageStatsToJson(const std::map<std::string, StageStats>& s);

// The `trajectory` notification params. BsplineTrajectory: degree, knot span, position and yaw
// control points. PiecewiseTrajectory: degree 0, no control points, plus `segments` (cubic
// coefficients, exact). Always `samples` at sample_rate_hz (t, p, v, a, yaw, yaw_rate).
json trajectoryToJson(const planner::Trajectory& traj, int64_t id, double activation_s, double sample_rate_hz);
// The inverse for clients that evaluate trajectories (B-spline or piecewise segments); null with
// a message when the notification carries neither.
std::shared_ptr<const planner::Trajectory> trajectoryFromJson(const json& params, std::string* why);

}  // namespace faep::proto
