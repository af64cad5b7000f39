// `faep explore` end to end on the small maze: completion, coverage, determinism, output files,
// and clear errors for bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct RunResult {
  int exit_code;
  std::string output;  // stdout + stderr
};

RunResult run(const std::string& args) {
  const std::string cmd = std::string(FAEP_BIN_DIR) + "/faep " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

json readJson(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

fs::path tempDir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("faep_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

TEST(ExploreCli, MazeClassicCompletesDeterministically) {
  const fs::path a = tempDir("maze_a"), b = tempDir("maze_b");
  const std::string common = "explore --scene maze --planner classic --seed 1 --compute-time zero --time-limit-s 400 --out ";
  RunResult ra = run(common + a.string());
  ASSERT_EQ(ra.exit_code, 0) << ra.output;
  RunResult rb = run(common + b.string());
  ASSERT_EQ(rb.exit_code, 0) << rb.output;
  for (const char* f : {"report.json", "progress.csv", "trajectory.csv", "map.bt", "report.html"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  json ja = readJson(a / "report.json"), jb = readJson(b / "report.json");
  EXPECT_EQ(ja["termination"], "no_frontier") << ja.dump(2);
  EXPECT_GE(ja["coverage_ratio"].get<double>(), 0.95);
  EXPECT_EQ(ja["collisions"].get<int>(), 0);
  for (const char* k : {"scene", "planner", "seed", "exploration_time_s", "flight_distance_m", "explored_volume_m3",
                        "coverage_ratio", "termination", "collisions", "replans", "stage_ms", "max_speed_mps",
                        "max_acc_mps2", "max_yaw_rate_radps", "wall_time_s", "realtime_factor"})
    EXPECT_TRUE(ja.contains(k)) << k;
  // Same seed, zero compute time: identical reports but for wall-clock fields.
  for (json* j : {&ja, &jb}) {
    j->erase("wall_time_s");
    j->erase("realtime_factor");
    j->erase("stage_ms");
  }
  EXPECT_EQ(ja, jb);
  std::ifstream ta(a / "trajectory.csv"), tb(b / "trajectory.csv");
  std::string sa((std::istreambuf_iterator<char>(ta)), {}), sb((std::istreambuf_iterator<char>(tb)), {});
  EXPECT_EQ(sa, sb);
  fs::remove_all(a);
  fs::remove_all(b);
}

// Rendering the next frame ahead (sim.render_ahead, the default) changes only how fast the run
// goes: with it off, the report (wall-clock fields aside), the flown path and the progress are
// the same, and no frame is rendered ahead.
TEST(ExploreCli, RenderAheadDoesNotChangeTheRun) {
  const fs::path on = tempDir("ahead_on"), off = tempDir("ahead_off"), cfg_dir = tempDir("ahead_cfg");
  fs::create_directories(cfg_dir);
  const fs::path config = cfg_dir / "config.json";
  {
    std::ofstream c(config);
    c << R"({"sim": {"render_ahead": false}})";
  }
  // The classic planner: its searches have no wall-clock budgets (FUEL's and FAEP's optimisers
  // do, and a slow build can hit them differently in two runs). Its plans start at once, so some
  // frames are rendered again from the real pose: both paths of the renderer are exercised.
  const std::string common = "explore --scene maze --planner classic --seed 1 --compute-time zero --time-limit-s 30 --out ";
  ASSERT_EQ(run(common + on.string()).exit_code, 0);
  ASSERT_EQ(run(common + off.string() + " --config " + config.string()).exit_code, 0);
  json a = readJson(on / "report.json"), b = readJson(off / "report.json");
  EXPECT_GT(a["frames_rendered_ahead"].get<int>(), a["frames_integrated"].get<int>() * 9 / 10);
  EXPECT_LT(a["frames_rendered_ahead"].get<int>(), a["frames_integrated"].get<int>());
  EXPECT_EQ(b["frames_rendered_ahead"].get<int>(), 0);
  for (json* j : {&a, &b}) {
    for (const char* k : {"wall_time_s", "realtime_factor", "stage_ms", "frames_rendered_ahead"}) j->erase(k);
  }
  EXPECT_EQ(a, b);
  for (const char* f : {"trajectory.csv", "progress.csv"}) {
    std::ifstream ta(on / f), tb(off / f);
    std::string sa((std::istreambuf_iterator<char>(ta)), {}), sb((std::istreambuf_iterator<char>(tb)), {});
    EXPECT_EQ(sa, sb) << f;
  }
  fs::remove_all(on);
  fs::remove_all(off);
  fs::remove_all(cfg_dir);
}

// FUEL and FAEP on the maze: complete, safe and within the paper's limits (v 2 m/s, a 2 m/s^2,
// yaw rate 1 rad/s) with the issue's tolerances (1.05 v, 1.1 a, 1.05 yaw rate).
TEST(ExploreCli, MazeFuelAndFaepCompleteWithinLimits) {
  for (const std::string planner : {"fuel", "faep"}) {
    const fs::path dir = tempDir("maze_" + planner);
    RunResult r = run("explore --scene maze --planner " + planner +
                      " --seed 1 --compute-time zero --time-limit-s 300 --out " + dir.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const json j = readJson(dir / "report.json");
    EXPECT_EQ(j["termination"], "no_frontier") << planner << " " << j.dump(2);
    EXPECT_GE(j["coverage_ratio"].get<double>(), 0.95) << planner;
    EXPECT_EQ(j["collisions"].get<int>(), 0) << planner;
    EXPECT_LE(j["max_speed_mps"].get<double>(), 1.05 * 2.0) << planner;
    EXPECT_LE(j["max_acc_mps2"].get<double>(), 1.1 * 2.0) << planner;
    EXPECT_LE(j["max_yaw_rate_radps"].get<double>(), 1.05 * 1.0) << planner;
    for (const char* stage : {"frontier", "viewpoints", "cost_matrix", "tour", "refine", "trajectory", "heading"})
      EXPECT_TRUE(j["stage_ms"].contains(stage)) << planner << " " << stage;
    fs::remove_all(dir);
  }
}

TEST(ExploreCli, BadInputGivesClearErrors) {
  RunResult r = run("explore --scene nowhere --out /tmp/faep_never");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("nowhere"), std::string::npos) << r.output;

  const fs::path cfg = fs::temp_directory_path() / ("faep_bad_cfg_" + std::to_string(::getpid()) + ".json");
  {
    std::ofstream out(cfg);
    out << R"({"map": {"resolution_m": -0.1}})";
  }
  r = run("explore --scene maze --config " + cfg.string() + " --out /tmp/faep_never");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("map.resolution_m = -0.1"), std::string::npos) << r.output;
  {
    std::ofstream out(cfg);
    out << R"({"map": {"resolution": 0.2}})";
  }
  r = run("config --config " + cfg.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("unknown config key 'map.resolution'"), std::string::npos) << r.output;
  fs::remove(cfg);

  r = run("explore --scene maze --planner nope --out /tmp/faep_never");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("unknown planner 'nope'"), std::string::npos) << r.output;
  r = run("explore --scene maze --compute-time soon --out /tmp/faep_never");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--compute-time 'soon'"), std::string::npos) << r.output;
}

TEST(ConfigCli, DumpIsJsonWithAllSections) {
  RunResult r = run("config --dump");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = json::parse(r.output);
  EXPECT_TRUE(j.contains("map"));
  EXPECT_TRUE(j["sensing"]["no_return_as_free"].get<bool>());
}

}  // namespace

namespace {

// report.json's budget_overruns (README of bench/results/2026-12-17-time-limits): with budgets too
// small to keep (0.001 ms for the ATSP, 1 us for the optimiser) every call runs past them and
// the report counts them; with the defaults nothing is over (the tour's ATSP has no time limit).
TEST(ExploreCli, ReportCountsBudgetOverruns) {
  const fs::path out = tempDir("budgets"), tight = tempDir("budgets_tight");
  const std::string common = "explore --scene maze --planner faep --seed 1 --compute-time zero --time-limit-s 8 --out ";
  RunResult r = run(common + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json b = readJson(out / "report.json")["budget_overruns"];
  EXPECT_EQ(b["atsp"]["count"].get<int>(), 0) << b.dump();
  EXPECT_EQ(b["atsp"]["max_ms"].get<double>(), 0.0) << b.dump();
  EXPECT_TRUE(b["bspline_opt"]["count"].is_number_integer()) << b.dump();
  fs::create_directories(tight);
  const fs::path cfg = tight / "tight.json";
  std::ofstream(cfg) << R"({"tour": {"atsp": {"time_limit_ms": 0.001, "exact_max_nodes": 0}},
                           "motion": {"optimizer": {"max_time_s": 1e-6}}})";
  // Deterministic mode (zero): the wall-clock limits do not apply, nothing overruns.
  r = run(common + (tight / "zero").string() + " --config " + cfg.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json z = readJson(tight / "zero" / "report.json")["budget_overruns"];
  EXPECT_EQ(z["atsp"]["count"].get<int>(), 0) << z.dump();
  EXPECT_EQ(z["bspline_opt"]["count"].get<int>(), 0) << z.dump();
  // Measured mode keeps them, as a real vehicle would: the tight limits are overrun.
  std::string measured = common;
  measured.replace(measured.find("--compute-time zero"), 19, "--compute-time measured");
  r = run(measured + (tight / "run").string() + " --config " + cfg.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json report = readJson(tight / "run" / "report.json");
  const json t = report["budget_overruns"];
  EXPECT_GT(t["atsp"]["count"].get<int>(), 0) << t.dump();
  EXPECT_GT(t["atsp"]["max_ms"].get<double>(), 0.0) << t.dump();
  EXPECT_GT(t["bspline_opt"]["count"].get<int>(), 0) << t.dump();
  EXPECT_GT(t["bspline_opt"]["max_ms"].get<double>(), 0.0) << t.dump();
  // The same figures as the stage entries they come from.
  EXPECT_EQ(t["atsp"]["count"], report["stage_ms"]["budget_overrun.atsp"]["count"]);
  fs::remove_all(out);
  fs::remove_all(tight);
}

}  // namespace
