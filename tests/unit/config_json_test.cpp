// Configuration JSON codec: dump, partial override, errors that name the key.
#include "faep/proto/config_json.h"

#include <gtest/gtest.h>

using faep::proto::applyConfigJson;
using faep::proto::configToJson;
using nlohmann::json;

TEST(ConfigJson, DumpHasEverySectionAndRoundTrips) {
  faep::service::RunConfig config;
  const json dumped = configToJson(config);
  for (const char* section : {"map", "sensing", "limits", "frontier", "astar", "planner", "sim"})
    EXPECT_TRUE(dumped.contains(section)) << section;
  EXPECT_DOUBLE_EQ(dumped["map"]["resolution_m"].get<double>(), 0.1);
  EXPECT_EQ(dumped["sim"]["camera"]["width_px"].get<int>(), 640);
  faep::service::RunConfig copy;
  copy.map.resolution_m = 0.2;
  std::string why;
  ASSERT_TRUE(applyConfigJson(dumped, &copy, &why)) << why;
  EXPECT_EQ(configToJson(copy), dumped);
}

TEST(ConfigJson, PartialOverrideChangesOnlyNamedKeys) {
  faep::service::RunConfig config;
  std::string why;
  ASSERT_TRUE(applyConfigJson(json::parse(R"({"limits": {"max_vel_mps": 1.5}, "sim": {"camera": {"fx_px": 300}}})"),
                              &config, &why))
      << why;
  EXPECT_DOUBLE_EQ(config.planner.limits.max_vel_mps, 1.5);
  EXPECT_DOUBLE_EQ(config.planner.limits.max_acc_mps2, 2.0);
  EXPECT_DOUBLE_EQ(config.sim.camera.fx_px, 300.0);
}

TEST(ConfigJson, UnknownKeyAndWrongTypeAreNamed) {
  faep::service::RunConfig config;
  std::string why;
  EXPECT_FALSE(applyConfigJson(json::parse(R"({"map": {"resolutoin_m": 0.2}})"), &config, &why));
  EXPECT_NE(why.find("unknown config key 'map.resolutoin_m'"), std::string::npos) << why;
  EXPECT_FALSE(applyConfigJson(json::parse(R"({"sensing": {"pixel_skip": 1.5}})"), &config, &why));
  EXPECT_NE(why.find("'sensing.pixel_skip' must be an integer"), std::string::npos) << why;
  EXPECT_FALSE(applyConfigJson(json::parse(R"({"nope": {}})"), &config, &why));
  EXPECT_NE(why.find("unknown config key 'nope'"), std::string::npos) << why;
  // A failed override leaves the configuration untouched.
  EXPECT_EQ(config.sensing.pixel_skip, 2);
}

TEST(ConfigJson, RangeErrorsComeFromIsValid) {
  faep::service::RunConfig config;
  std::string why;
  ASSERT_TRUE(applyConfigJson(json::parse(R"({"limits": {"max_vel_mps": -1}})"), &config, &why));
  EXPECT_FALSE(config.IsValid(&why));
  EXPECT_NE(why.find("limits.max_vel_mps = -1"), std::string::npos) << why;
}
