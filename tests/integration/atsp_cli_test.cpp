// Runs `faep atsp` on a committed TSPLIB instance and checks its JSON line and exit codes.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <memory>
#include <string>

namespace {

struct CliRun {
  std::string out;
  int status = -1;
};

CliRun runCli(const std::string& args) {
  const std::string cmd = std::string(FAEP_BIN_DIR) + "/faep atsp " + args + " 2>/dev/null";
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t got;
  while ((got = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), got);
  r.status = pclose(p);
  return r;
}

TEST(AtspCli, SolvesFtv33AndPrintsOneJsonObject) {
  const CliRun r = runCli(std::string(FAEP_TEST_DATA_DIR) + "/tsplib/ftv33.atsp --time-limit-ms 0 --max-iterations 3000");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("n").get<int>(), 34);
  const auto tour = j.at("tour").get<std::vector<int>>();
  ASSERT_EQ(tour.size(), 34u);
  EXPECT_EQ(tour.front(), 0);
  EXPECT_GE(j.at("cost").get<double>(), 1286);
  EXPECT_LE(j.at("cost").get<double>(), 1286 * 1.01);
  EXPECT_TRUE(j.at("ms").is_number());
}

TEST(AtspCli, MissingFileFailsWithNonZeroExit) {
  const CliRun r = runCli("/nonexistent/none.atsp");
  EXPECT_NE(r.status, 0);
  EXPECT_TRUE(r.out.empty()) << r.out;
}

}  // namespace
