// `faep oracle` from its documented interface (README): the report of `faep explore` plus the
// viewpoint count and the tour's lower bound, deterministic, with clear errors for bad input.
#include <gtest/gtest.h>

#include "cli_run.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using faep::test::RunResult;
const auto run = faep::test::runFaep;
const auto readJson = faep::test::readJsonFile;
const auto tempDir = faep::test::freshTempDir;

TEST(OracleCli, MazeTourReportAndDeterminism) {
  const fs::path a = tempDir("oracle_a"), b = tempDir("oracle_b");
  const std::string common = "oracle --scene maze --coverage 0.95 --out ";
  const RunResult ra = run(common + a.string());
  ASSERT_EQ(ra.exit_code, 0) << ra.output;
  const RunResult rb = run(common + b.string());
  ASSERT_EQ(rb.exit_code, 0) << rb.output;
  for (const char* f : {"report.json", "progress.csv", "trajectory.csv", "map.bt", "report.html"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  const json ja = readJson(a / "report.json"), jb = readJson(b / "report.json");
  EXPECT_EQ(ja["planner"], "oracle");
  EXPECT_EQ(ja["termination"], "no_frontier") << ja.dump(2);
  EXPECT_EQ(ja["collisions"].get<int>(), 0);
  EXPECT_GE(ja["coverage_ratio"].get<double>(), 0.9);
  EXPECT_GT(ja["viewpoint_count"].get<int>(), 0);
  const double bound = ja["tour_lower_bound_s"].get<double>(), flown = ja["exploration_time_s"].get<double>();
  EXPECT_GT(bound, 0.0);
  EXPECT_GE(flown, bound);
  EXPECT_DOUBLE_EQ(ja["target_coverage"].get<double>(), 0.95);
  // The time split: four parts that add up to the flown time (to a frame).
  const json& t = ja["time_split"];
  const double sum = t["new_space_s"].get<double>() + t["explored_space_s"].get<double>() +
                     t["turning_s"].get<double>() + t["stopped_s"].get<double>();
  EXPECT_NEAR(sum, flown, 0.1);
  // Compute time zero (the default): the same report, wall-clock fields aside.
  for (const char* k : {"exploration_time_s", "flight_distance_m", "coverage_ratio", "viewpoint_count", "tour_lower_bound_s"})
    EXPECT_EQ(ja[k], jb[k]) << k;
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(OracleCli, BadCoverageIsAnError) {
  const RunResult r = run("oracle --scene maze --coverage 1.5 --out " + tempDir("oracle_bad").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("coverage"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1.5"), std::string::npos) << r.output;
  const RunResult s = run("oracle --scene no_such_scene --coverage 0.9 --out " + tempDir("oracle_bad2").string());
  EXPECT_NE(s.exit_code, 0);
  EXPECT_NE(s.output.find("no_such_scene"), std::string::npos) << s.output;
}

}  // namespace
