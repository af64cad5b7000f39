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

// tour.hierarchy (the hierarchical tour above a cluster count): parsed, range-checked by name.
TEST(ConfigJson, TourHierarchySectionParsesAndIsChecked) {
  faep::service::RunConfig config;
  std::string why;
  ASSERT_TRUE(applyConfigJson(
      json::parse(R"({"tour": {"hierarchy": {"min_clusters": 0, "fine_clusters": 30, "region_m": 15}}})"),
      &config, &why))
      << why;
  EXPECT_EQ(config.planner.tour.hierarchy.min_clusters, 0);
  EXPECT_EQ(config.planner.tour.hierarchy.fine_clusters, 30);
  EXPECT_DOUBLE_EQ(config.planner.tour.hierarchy.region_m, 15.0);
  EXPECT_TRUE(config.IsValid(&why)) << why;
  ASSERT_TRUE(applyConfigJson(json::parse(R"({"tour": {"hierarchy": {"fine_clusters": 1}}})"), &config, &why));
  EXPECT_FALSE(config.IsValid(&why));
  EXPECT_NE(why.find("tour.hierarchy.fine_clusters = 1 must be in [2, 200]"), std::string::npos) << why;
}

// The heading's early-turn switches at their extremes, as a config file gives them: accepted
// values reach the planner, out-of-range ones fail validation naming the key and the range.
TEST(ConfigJson, EarlyTurnFieldsAtTheirExtremes) {
  struct Case {
    const char* json;
    bool valid;
    const char* message;
  };
  const Case cases[] = {
      {R"({"heading": {"early_turn_factor": 0}})", true, ""},
      {R"({"heading": {"early_turn_factor": 1}})", true, ""},
      {R"({"heading": {"early_turn_factor": 100}})", true, ""},
      {R"({"heading": {"early_turn_factor": 0.5}})", false, "heading.early_turn_factor = 0.5 must be 0 (off) or in [1, 100]"},
      {R"({"heading": {"early_turn_factor": -1}})", false, "must be 0 (off) or in [1, 100]"},
      {R"({"heading": {"early_turn_factor": 1e308}})", false, "must be 0 (off) or in [1, 100]"},
      {R"({"heading": {"early_turn_min_s": 60}})", true, ""},
      {R"({"heading": {"early_turn_min_s": 0.1}})", true, ""},
      {R"({"heading": {"early_turn_min_s": 0}})", false, "heading.early_turn_min_s = 0 must be in [0.1, 60]"},
      {R"({"heading": {"early_turn_min_s": 18446744073709551616}})", false, "heading.early_turn_min_s"},
      {R"({"heading": {"time_bound_scale": 0}})", true, ""},
      {R"({"heading": {"time_bound_scale": 1.5}})", false, "heading.time_bound_scale = 1.5 must be in [0, 1]"},
      {R"({"heading": {"time_bound_scale": -0.1}})", false, "heading.time_bound_scale = -0.1 must be in [0, 1]"},
  };
  for (const Case& c : cases) {
    faep::service::RunConfig config;
    std::string why;
    ASSERT_TRUE(applyConfigJson(json::parse(c.json), &config, &why)) << c.json << ": " << why;
    EXPECT_EQ(config.IsValid(&why), c.valid) << c.json << ": " << why;
    if (!c.valid) EXPECT_NE(why.find(c.message), std::string::npos) << c.json << ": " << why;
  }
  faep::service::RunConfig config;
  std::string why;
  EXPECT_FALSE(applyConfigJson(json::parse(R"({"heading": {"time_bound_scale": "x"}})"), &config, &why));
  EXPECT_NE(why.find("'heading.time_bound_scale' must be a number"), std::string::npos) << why;
}
