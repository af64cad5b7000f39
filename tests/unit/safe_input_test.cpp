// proto-json against hostile input (issue #19): the depth-bounded parse, the ids that may be
// echoed, the documented number ranges with their typed errors (field, value, range), 64-bit
// integers checked before narrowing, and the cap on trajectory samples. Written from
// proto-json/PROTOCOL.md ("Limits", "Ranges").
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "faep/proto/config_json.h"
#include "faep/proto/messages.h"
#include "faep/proto/ranges.h"
#include "faep/proto/safe_json.h"

namespace faep::proto {
namespace {

std::string nested(int depth, const std::string& open, const std::string& close) {
  std::string s;
  for (int i = 0; i < depth; ++i) s += open;
  for (int i = 0; i < depth; ++i) s += close;
  return s;
}

// Runs f, expects a ProtocolError of class c naming field; returns it.
template <class F>
Error expectError(F&& f, ErrorClass c, const std::string& field) {
  try {
    f();
  } catch (const ProtocolError& e) {
    EXPECT_EQ(errorClassName(e.error.cls), std::string(errorClassName(c))) << e.error.message;
    EXPECT_EQ(e.error.data.value("field", ""), field) << e.error.message;
    return e.error;
  }
  ADD_FAILURE() << "no error for " << field;
  return Error();
}

TEST(SafeInput, NestingDepthIsCountedOutsideStrings) {
  EXPECT_EQ(jsonNestingDepth("{}"), 1);
  EXPECT_EQ(jsonNestingDepth(R"({"a": [1, {"b": []}]})"), 4);
  EXPECT_EQ(jsonNestingDepth(R"({"a": "[[[[\"[[[["})"), 1);
  EXPECT_EQ(jsonNestingDepth(nested(100000, "[", "]"), 64), 65);
}

TEST(SafeInput, DeepNestingIsAParseErrorBeforeAnythingIsBuilt) {
  json msg;
  Error e;
  // An id nested 100 000 deep, params nested 150 000 deep (issue #19, kind 1).
  const std::string deep_id = R"({"id": )" + nested(100000, "[", "]") + R"(, "method": "hello"})";
  EXPECT_FALSE(parseMessage(deep_id, &msg, &e));
  EXPECT_EQ(e.cls, ErrorClass::kParseError);
  EXPECT_NE(e.message.find("nested deeper than 64"), std::string::npos) << e.message;
  EXPECT_TRUE(msg.is_null());
  const std::string deep_params = R"({"id": 1, "method": "hello", "params": )" + nested(150000, R"({"a":)", "}") + "}";
  EXPECT_FALSE(parseMessage(deep_params, &msg, &e));
  EXPECT_EQ(e.cls, ErrorClass::kParseError);
  // 64 levels are fine, 65 are not.
  EXPECT_TRUE(parseMessage(R"({"id": 1, "p": )" + nested(63, "[", "]") + "}", &msg, &e));
  EXPECT_FALSE(parseMessage(R"({"id": 1, "p": )" + nested(64, "[", "]") + "}", &msg, &e));
  // NaN is not JSON.
  EXPECT_FALSE(parseMessage(R"({"id": 1, "x": NaN})", &msg, &e));
  EXPECT_EQ(e.cls, ErrorClass::kParseError);
}

TEST(SafeInput, OnlyIntegersAndShortStringsAreEchoed) {
  EXPECT_TRUE(isEchoableId(json(7)));
  EXPECT_TRUE(isEchoableId(json(18446744073709551615ull)));
  EXPECT_TRUE(isEchoableId(json(-3)));
  EXPECT_TRUE(isEchoableId(json(std::string(128, 'x'))));
  EXPECT_FALSE(isEchoableId(json(std::string(129, 'x'))));
  EXPECT_FALSE(isEchoableId(json(1.5)));
  EXPECT_FALSE(isEchoableId(json::array({1})));
  EXPECT_FALSE(isEchoableId(json::object()));
  EXPECT_FALSE(isEchoableId(json(true)));
  EXPECT_TRUE(echoableId(json{{"id", json::array({json::array()})}}).is_null());
  EXPECT_EQ(echoableId(json{{"id", "a"}}), json("a"));
  EXPECT_TRUE(echoableId(json::array()).is_null());
}

TEST(SafeInput, IntegersAreRangeCheckedBeforeNarrowing) {
  // pixel_skip 2^32 + 2 must not be read as 2 (issue #19, lesser).
  faep::service::RunConfig run;
  std::string why;
  EXPECT_FALSE(applyConfigJson(json::parse(R"({"sensing": {"pixel_skip": 4294967298}})"), &run, &why));
  EXPECT_NE(why.find("sensing.pixel_skip"), std::string::npos) << why;
  EXPECT_FALSE(applyConfigJson(json::parse(R"({"sensing": {"pixel_skip": 18446744073709551615}})"), &run, &why));
  EXPECT_FALSE(applyConfigJson(json::parse(R"({"sensing": {"pixel_skip": -4294967294}})"), &run, &why));
  EXPECT_TRUE(applyConfigJson(json::parse(R"({"sensing": {"pixel_skip": 3}})"), &run, &why)) << why;
  EXPECT_EQ(run.sensing.pixel_skip, 3);
  // getInt: an unsigned 2^64 - 1 must not wrap to -1 and pass [-5, 5].
  const json p = json::parse(R"({"width": 18446744073709551615, "height": 4294967298})");
  expectError([&] { getInt(p, "params", "width", -5, 5); }, ErrorClass::kInvalidParams, "params.width");
  expectError([&] { getInt(p, "params", "height", 1, 8192); }, ErrorClass::kInvalidParams, "params.height");
}

TEST(SafeInput, RangeErrorsNameFieldValueAndRange) {
  const json p = json::parse(R"({"stamp": 1e15})");
  const Error e = expectError([&] { getNumberIn(p, "params", "stamp", ranges::kStamp); }, ErrorClass::kInvalidParams,
                              "params.stamp");
  EXPECT_EQ(e.message, "params.stamp = 1e+15 must be in [-10000000000, 10000000000] s");
  EXPECT_EQ(e.data["value"], 1e15);
  EXPECT_EQ(e.data["min"], -1e10);
  EXPECT_EQ(e.data["max"], 1e10);
  EXPECT_DOUBLE_EQ(getNumberIn(json::parse(R"({"stamp": -1e10})"), "params", "stamp", ranges::kStamp), -1e10);
  // A live client's wall-clock stamp (Unix time in 2026) is in range.
  EXPECT_DOUBLE_EQ(getNumberIn(json::parse(R"({"stamp": 1797542135.8})"), "params", "stamp", ranges::kStamp), 1797542135.8);
}

TEST(SafeInput, OdometryIsCheckedAgainstTheMapsReach) {
  const Box3 reach = reachOf(Box3{Vec3(-5, -5, -1), Vec3(5, 5, 3)});
  EXPECT_DOUBLE_EQ(reach.max_m.x(), 105.0);
  const auto odo = [](const std::string& s) { return json::parse(s); };
  const auto st = decodeOdometry(odo(R"({"stamp": 1, "position": [1, 2, 1], "yaw": 0.5})"), reach);
  EXPECT_DOUBLE_EQ(st.p_W.y(), 2.0);
  expectError([&] { decodeOdometry(odo(R"({"stamp": 1, "position": [2e307, 0, 1], "yaw": 0})"), reach); },
              ErrorClass::kInvalidParams, "params.position");
  expectError([&] { decodeOdometry(odo(R"({"stamp": 1e15, "position": [0, 0, 1], "yaw": 0})"), reach); },
              ErrorClass::kInvalidParams, "params.stamp");
  expectError([&] { decodeOdometry(odo(R"({"stamp": 1, "position": [0, 0, 1], "yaw": 0, "velocity": [1e308, 0, 0]})"), reach); },
              ErrorClass::kInvalidParams, "params.velocity");
  expectError([&] { decodeOdometry(odo(R"({"stamp": 1, "position": [0, 0, 1], "yaw": 1e300})"), reach); },
              ErrorClass::kInvalidParams, "params.yaw");
  expectError([&] { decodeOdometry(odo(R"({"stamp": 1, "position": [0, null, 1], "yaw": 0})"), reach); },
              ErrorClass::kInvalidParams, "params.position");
}

TEST(SafeInput, FramesAreCheckedAgainstTheMapsReach) {
  const Box3 reach = reachOf(Box3{Vec3(-5, -5, -1), Vec3(5, 5, 3)});
  const json far = json::parse(R"({"stamp": 1, "origin": [-1e308, 0, 1], "points": [[0, 0, 1]]})");
  expectError([&] { decodePointsFrame(far, "", reach); }, ErrorClass::kInvalidParams, "params.origin");
  const json big = json::parse(R"({"stamp": 1, "origin": [0, 0, 1], "points": [[0, 0, 1], [1e300, 0, 1]]})");
  expectError([&] { decodePointsFrame(big, "", reach); }, ErrorClass::kInvalidParams, "params.points");
  // float32 inf in an attachment.
  float xyz[3] = {0.0f, HUGE_VALF, 1.0f};
  const std::string att(reinterpret_cast<const char*>(xyz), 12);
  expectError([&] { decodePointsFrame(json::parse(R"({"stamp": 1, "origin": [0, 0, 1]})"), att, reach); },
              ErrorClass::kBadFrame, "params.points");
  const PointsFrame ok = decodePointsFrame(json::parse(R"({"stamp": 2, "origin": [0, 0, 1], "points": [[1, 0, 1]]})"), "", reach);
  EXPECT_EQ(ok.points.size(), 1u);
  const json pose = json::parse(
      R"({"stamp": 1, "pose": {"position": [2e307, 0, 1], "orientation": [1, 0, 0, 0]}, "encoding": "16UC1", "width": 8, "height": 6})");
  expectError([&] { decodeDepthHeader(pose, reach); }, ErrorClass::kInvalidParams, "params.pose.position");
}

TEST(SafeInput, StampsMustNotDecrease) {
  checkStampOrder(5.0, 5.0);  // equal: odometry, then the frame of the same stamp
  checkStampOrder(5.1, 5.0);
  const Error e = expectError([] { checkStampOrder(4.0, 5.0); }, ErrorClass::kInvalidParams, "params.stamp");
  EXPECT_EQ(e.data["min"], 5.0);
}

TEST(SafeInput, CameraFocalLengthsHaveARange) {
  const json c = json::parse(R"({"width": 640, "height": 480, "fx": 1e-307, "fy": 400, "cx": 320, "cy": 240})");
  const Error e = expectError([&] { getCamera(c, "params.camera"); }, ErrorClass::kInvalidParams, "params.camera.fx");
  EXPECT_NE(e.message.find("[1, 1000000] px"), std::string::npos) << e.message;
}

TEST(SafeInput, TrajectorySamplesAreCappedFromDurationTimesRate) {
  EXPECT_EQ(trajectorySampleCount(1.0, 20), 22.0);  // 0, 0.05, ..., 1.0 and the break check
  EXPECT_EQ(trajectorySampleCount(5.0, 0), 0.0);
  EXPECT_TRUE(std::isinf(trajectorySampleCount(1e308 * 10, 20)));
  checkTrajectorySamples(999.0, 20);  // 19 982 samples: fine
  // 5400 s at 1000 Hz (issue #19, kind 9): 5.4 million samples.
  const Error e = expectError([&] { checkTrajectorySamples(5400, 1000); }, ErrorClass::kInvalidParams,
                              "params.sample_rate_hz");
  EXPECT_EQ(e.data["max_samples"], kMaxTrajectorySamples);
  expectError([&] { checkTrajectorySamples(1e154, 1); }, ErrorClass::kInvalidParams, "params.sample_rate_hz");
}

}  // namespace
}  // namespace faep::proto
