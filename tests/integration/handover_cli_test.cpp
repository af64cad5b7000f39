// Hand-overs a vehicle can fly (issue #20), from the documented report fields alone: for every
// planner, with compute time zero and with a fixed compute time longer than FUEL's 0.2 s start
// offset (a late planner, deterministically), `faep explore` reports `handover_max` within
// |dp| <= 1 cm, |dv| <= 0.05 m/s, |da| <= 0.5 m/s^2, |dyaw| <= 0.02 rad, |dyaw rate| <= 0.05 rad/s
// and flown speed, acceleration and yaw rate within the limits (+5 %).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

int run(const std::string& args, std::string* out) {
  const std::string cmd = std::string(FAEP_BIN_DIR) + "/faep " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, pipe)) out->append(buf, n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct Case {
  const char* planner;
  const char* compute_time;
};

// Printed by value, not as the bytes of two pointers, so that the test names ctest lists are the
// same in every build.
void PrintTo(const Case& c, std::ostream* os) { *os << c.planner << ", compute time " << c.compute_time; }

class HandoverCli : public ::testing::TestWithParam<Case> {};

TEST_P(HandoverCli, HandoversAndFlownLimitsWithinBounds) {
  const Case c = GetParam();
  const fs::path dir = fs::temp_directory_path() /
                       ("faep_handover_" + std::string(c.planner) + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::string out;
  // The maze, 60 s of flight: long enough for tens of hand-overs, short enough for CI.
  const int rc = run(std::string("explore --scene maze --planner ") + c.planner + " --seed 1 --compute-time " +
                         c.compute_time + " --time-limit-s 60 --out " + dir.string(),
                     &out);
  ASSERT_EQ(rc, 0) << out;
  std::ifstream in(dir / "report.json");
  const json r = json::parse(in);
  const json& h = r.at("handover_max");
  SCOPED_TRACE(h.dump());
  EXPECT_GE(h.at("count").get<int>(), 3);
  EXPECT_LE(h.at("dp_m").get<double>(), 0.01);
  EXPECT_LE(h.at("dv_mps").get<double>(), 0.05);
  EXPECT_LE(h.at("da_mps2").get<double>(), 0.5);
  EXPECT_LE(h.at("dyaw_rad").get<double>(), 0.02);
  EXPECT_LE(h.at("dyaw_rate_radps").get<double>(), 0.05);
  // The limits of `faep config --dump` (limits section): 2 m/s, 2 m/s^2, 1 rad/s.
  EXPECT_LE(r.at("max_speed_mps").get<double>(), 2.0 * 1.05);
  EXPECT_LE(r.at("max_acc_mps2").get<double>(), 2.0 * 1.05);
  EXPECT_LE(r.at("max_yaw_rate_radps").get<double>(), 1.0 * 1.05);
  EXPECT_EQ(r.at("collisions").get<int>(), 0);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    Planners, HandoverCli,
    ::testing::Values(Case{"classic", "zero"}, Case{"fuel", "zero"}, Case{"faep", "zero"}, Case{"nbvp", "zero"},
                      Case{"aeplanner", "zero"}, Case{"classic", "0.3"}, Case{"fuel", "0.3"}, Case{"faep", "0.3"},
                      Case{"nbvp", "0.3"}, Case{"aeplanner", "0.3"}),
    [](const ::testing::TestParamInfo<Case>& i) {
      std::string ct = i.param.compute_time;
      return std::string(i.param.planner) + "_" + (ct == "zero" ? "zero" : "fixed");
    });

}  // namespace
