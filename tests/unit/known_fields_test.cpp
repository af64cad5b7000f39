// The server's params table (known_fields.h) equals the schemas' params properties, method by
// method, and an unknown field is invalid_params naming it (PROTOCOL.md "Messages").
#include "faep/proto/known_fields.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "faep/proto/messages.h"

namespace faep::proto {
namespace {

const std::string kSchemas = std::string(FAEP_TEST_DATA_DIR) + "/../../proto-json/schemas/v1";

TEST(KnownFields, EveryRequestSchemaMatchesTheTable) {
  int methods = 0;
  for (const auto& e : std::filesystem::directory_iterator(kSchemas)) {
    std::ifstream in(e.path());
    const nlohmann::json schema = nlohmann::json::parse(in);
    if (!schema.contains("$defs")) continue;
    for (const char* kind : {"request", "notification"}) {
      if (!schema["$defs"].contains(kind)) continue;
      const auto& def = schema["$defs"][kind]["properties"];
      if (!def.contains("method") || !def["method"].contains("const")) continue;
      const std::string method = def["method"]["const"];
      std::set<std::string> in_schema;
      if (def.contains("params") && def["params"].contains("properties"))
        for (auto it = def["params"]["properties"].begin(); it != def["params"]["properties"].end(); ++it)
          in_schema.insert(it.key());
      const std::set<std::string>* table = knownParams(method);
      ASSERT_NE(table, nullptr) << method;
      EXPECT_EQ(*table, in_schema) << method << " (" << e.path().filename() << ")";
      if (def.contains("params")) {
        EXPECT_EQ(def["params"].value("additionalProperties", true), false) << method;
      }
      ++methods;
    }
  }
  EXPECT_GE(methods, 16);
}

TEST(KnownFields, UnknownFieldsNameThemselves) {
  try {
    checkKnownParams("session.create", {{"exploration_box", {{"min", {0, 0, 0}}, {"max", {1, 1, 1}}}}, {"sample_rate", 5}});
    FAIL() << "accepted";
  } catch (const ProtocolError& e) {
    EXPECT_EQ(e.error.cls, ErrorClass::kInvalidParams);
    EXPECT_EQ(e.error.data["field"], "params.sample_rate");
  }
  try {
    checkKnownParams("session.create", {{"exploration_box", {{"min", {0, 0, 0}}, {"max", {1, 1, 1}}, {"centre", {0, 0, 0}}}}});
    FAIL() << "accepted";
  } catch (const ProtocolError& e) {
    EXPECT_EQ(e.error.data["field"], "params.exploration_box.centre");
  }
  EXPECT_NO_THROW(checkKnownParams("odometry", {{"session", "s1"}, {"stamp", 0}, {"position", {0, 0, 0}}, {"yaw", 0}}));
  EXPECT_NO_THROW(checkKnownParams("no.such.method", {{"anything", 1}}));  // method_not_found is the caller's
}

}  // namespace
}  // namespace faep::proto
