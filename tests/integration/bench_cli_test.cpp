// `faep bench` end to end: two planners on the maze, one seed, zero compute time and a time
// limit; every file of the harness and of each run is written, and an absent manifest is skipped.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct RunResult {
  int exit_code;
  std::string output;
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

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(BenchCli, MazeTwoPlannersOneSeedWritesEverything) {
  const fs::path dir = fs::temp_directory_path() / ("faep_test_bench_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const RunResult r = run("bench --scenes maze,/nonexistent/scene.json --planners faep,nbvp --seeds 1 --jobs 2 "
                          "--compute-time zero --time-limit-s 40 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("not found: skipped"), std::string::npos) << r.output;
  for (const char* f : {"table.md", "table.csv", "summary.json", "index.html"}) EXPECT_TRUE(fs::exists(dir / f)) << f;
  for (const char* run_dir : {"runs/maze-faep-s1", "runs/maze-nbvp-s1"})
    for (const char* f : {"report.json", "progress.csv", "trajectory.csv", "map.bt", "report.html"})
      EXPECT_TRUE(fs::exists(dir / run_dir / f)) << run_dir << "/" << f;

  // table.csv: a header and one row per method.
  std::istringstream csv(readText(dir / "table.csv"));
  std::string line;
  std::vector<std::string> rows;
  while (std::getline(csv, line))
    if (!line.empty()) rows.push_back(line);
  ASSERT_EQ(rows.size(), 3u) << readText(dir / "table.csv");
  EXPECT_EQ(rows[0].rfind("scene,method,runs,time_avg_s", 0), 0u);
  EXPECT_EQ(rows[1].rfind("maze,faep,1,", 0), 0u) << rows[1];
  EXPECT_EQ(rows[2].rfind("maze,nbvp,1,", 0), 0u) << rows[2];

  const std::string md = readText(dir / "table.md");
  EXPECT_NE(md.find("| maze | faep |"), std::string::npos) << md;
  EXPECT_NE(md.find("| nbvp |"), std::string::npos) << md;
  EXPECT_NE(md.find("Skipped scenes"), std::string::npos) << md;
  EXPECT_NE(md.find("n − 1"), std::string::npos);

  // summary.json: the groups with Table I statistics agree with the run reports (one run: std 0).
  const json s = json::parse(readText(dir / "summary.json"));
  ASSERT_EQ(s["groups"].size(), 2u);
  for (const auto& g : s["groups"]) {
    const json report = json::parse(readText(dir / "runs" / ("maze-" + g["method"].get<std::string>() + "-s1") / "report.json"));
    EXPECT_DOUBLE_EQ(g["exploration_time_s"]["avg"].get<double>(), report["exploration_time_s"].get<double>());
    EXPECT_DOUBLE_EQ(g["exploration_time_s"]["std"].get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(g["explored_volume_m3"]["max"].get<double>(), report["explored_volume_m3"].get<double>());
    EXPECT_EQ(g["collisions_total"].get<int>(), 0);
    EXPECT_EQ(report["planner"], g["method"]);
  }
  const std::string html = readText(dir / "index.html");
  EXPECT_NE(html.find("Explored volume over time"), std::string::npos);
  EXPECT_EQ(html.find("<script src"), std::string::npos);  // self-contained
  fs::remove_all(dir);
}

TEST(BenchCli, RejectsUnknownPlanner) {
  const RunResult r = run("bench --scenes maze --planners faep,bogus --seeds 1 --out /tmp/faep_bench_never");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("unknown planner 'bogus'"), std::string::npos) << r.output;
}

}  // namespace

// --resume reads finished runs back (same table) and flies again what ran with other options.
TEST(BenchCli, ResumeReusesRunsWithTheSameOptionsOnly) {
  const fs::path dir = fs::temp_directory_path() / ("faep_test_bench_resume_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string base = "bench --scenes maze --planners classic --seeds 1 --compute-time zero --out " + dir.string();
  const RunResult first = run(base + " --time-limit-s 20");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  ASSERT_TRUE(fs::exists(dir / "runs/maze-classic-s1/bench-run.json"));
  const std::string table = readText(dir / "table.csv");
  const std::string summary = readText(dir / "summary.json");

  const RunResult again = run(base + " --time-limit-s 20 --resume");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("(reused)"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("1 runs (1 reused, 0 failed)"), std::string::npos) << again.output;
  EXPECT_EQ(readText(dir / "table.csv"), table);
  // The page data and the summary come back too (the report's wall time included).
  EXPECT_EQ(readText(dir / "summary.json"), summary);

  // Another time limit is another run.
  const RunResult other = run(base + " --time-limit-s 10 --resume");
  ASSERT_EQ(other.exit_code, 0) << other.output;
  EXPECT_EQ(other.output.find("(reused)"), std::string::npos) << other.output;
  EXPECT_NE(readText(dir / "table.csv"), table);
  fs::remove_all(dir);
}

// The oracle row (README: `oracle` with `faep` in --planners) and the oracle_ratio column.
TEST(BenchCli, OracleRowAndRatio) {
  const fs::path dir = fs::temp_directory_path() / ("faep_test_bench_oracle_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const RunResult r = run("bench --scenes maze --planners faep,oracle --seeds 1 --jobs 2 --compute-time zero --out " +
                          dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream csv(readText(dir / "table.csv"));
  std::string header, faep_row, oracle_row;
  std::getline(csv, header);
  std::getline(csv, faep_row);
  std::getline(csv, oracle_row);
  EXPECT_NE(header.find(",oracle_ratio"), std::string::npos) << header;
  EXPECT_EQ(oracle_row.rfind("maze,oracle,1,", 0), 0u) << oracle_row;
  // The oracle_ratio column, found by its header (later columns may follow it).
  auto cell = [](const std::string& line, size_t column) {
    std::istringstream in(line);
    std::string c;
    for (size_t i = 0; i <= column && std::getline(in, c, ','); ++i) {
    }
    return c;
  };
  size_t ratio_column = 0;
  {
    std::istringstream in(header);
    std::string name;
    while (std::getline(in, name, ',') && name != "oracle_ratio") ++ratio_column;
  }
  EXPECT_EQ(cell(oracle_row, ratio_column), "1.0000") << header << "\n" << oracle_row;
  const json s = json::parse(readText(dir / "summary.json"));
  ASSERT_EQ(s["groups"].size(), 2u);
  const json& faep = s["groups"][0];
  const json& oracle = s["groups"][1];
  EXPECT_EQ(oracle["method"], "oracle");
  const double ratio = faep["exploration_time_s"]["avg"].get<double>() / oracle["exploration_time_s"]["avg"].get<double>();
  EXPECT_NEAR(faep["oracle_ratio"].get<double>(), ratio, 1e-9);
  EXPECT_GT(oracle["tour_lower_bound_s"]["avg"].get<double>(), 0.0);
  // The oracle's target: FAEP's (median) coverage ratio on the scene.
  EXPECT_DOUBLE_EQ(oracle["runs"][0]["target_coverage"].get<double>(), faep["runs"][0]["coverage_ratio"].get<double>());
  EXPECT_TRUE(faep["runs"][0].contains("time_split"));
  EXPECT_NE(readText(dir / "table.md").find("Oracle (full-knowledge tour"), std::string::npos);
  const RunResult bad = run("bench --scenes maze --planners fuel,oracle --seeds 1 --out " + (dir / "bad").string());
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("oracle needs faep"), std::string::npos) << bad.output;
  fs::remove_all(dir);
}
