// Tests of faep::tour::solveAtsp (exact and heuristic) and the TSPLIB reader.
#include "faep/tour/atsp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <string>

namespace faep::tour {
namespace {

const std::string kDataDir = std::string(FAEP_TEST_DATA_DIR) + "/tsplib/";

Eigen::MatrixXd randomMatrix(int n, uint64_t seed, double max_cost = 100) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> u(1, static_cast<int>(max_cost));
  Eigen::MatrixXd c(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c(i, j) = i == j ? 0 : u(rng);
  return c;
}

// Minimum over all (n-1)! orders of nodes 1..n-1 after node 0.
double bruteForce(const Eigen::MatrixXd& c, AtspMode mode) {
  const int n = static_cast<int>(c.rows());
  std::vector<int> t(n);
  std::iota(t.begin(), t.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    best = std::min(best, atspTourCost(c, t, mode));
  } while (std::next_permutation(t.begin() + 1, t.end()));
  return best;
}

// A tour is valid if it starts at 0 and is a permutation of 0..n-1.
void expectValidTour(const std::vector<int>& tour, int n) {
  ASSERT_EQ(static_cast<int>(tour.size()), n);
  EXPECT_EQ(tour.front(), 0);
  std::vector<int> s = tour;
  std::sort(s.begin(), s.end());
  for (int i = 0; i < n; ++i) EXPECT_EQ(s[i], i);
}

AtspConfig heuristicOnly(int max_iterations, uint64_t seed = 1) {
  AtspConfig cfg;
  cfg.exact_max_nodes = 0;
  cfg.time_limit_ms = 0;  // deterministic: iteration caps only
  cfg.max_iterations = max_iterations;
  cfg.seed = seed;
  return cfg;
}

TEST(AtspConfig, DefaultIsValidAndBadValuesAreExplained) {
  std::string why;
  EXPECT_TRUE(AtspConfig{}.IsValid(&why)) << why;
  AtspConfig cfg;
  cfg.exact_max_nodes = kAtspMaxExactNodes + 1;
  EXPECT_FALSE(cfg.IsValid(&why));
  EXPECT_NE(why.find("exact_max_nodes"), std::string::npos) << why;
  cfg = AtspConfig{};
  cfg.max_restarts = 0;
  EXPECT_FALSE(cfg.IsValid(&why));
  EXPECT_NE(why.find("max_restarts"), std::string::npos) << why;
}

TEST(Atsp, RejectsBadMatrices) {
  const AtspConfig cfg;
  EXPECT_FALSE(solveAtsp(Eigen::MatrixXd(0, 0), AtspMode::kClosedTour, cfg).ok);
  EXPECT_FALSE(solveAtsp(Eigen::MatrixXd::Zero(3, 4), AtspMode::kClosedTour, cfg).ok);
  Eigen::MatrixXd c = randomMatrix(5, 1);
  c(1, 2) = std::numeric_limits<double>::quiet_NaN();
  const AtspResult r = solveAtsp(c, AtspMode::kClosedTour, cfg);
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.tour.empty());
  EXPECT_NE(r.message.find("cost(1, 2)"), std::string::npos) << r.message;
  // An infinite diagonal is fine: it is ignored.
  c = randomMatrix(5, 1);
  c(3, 3) = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(solveAtsp(c, AtspMode::kClosedTour, cfg).ok);
}

TEST(Atsp, TrivialSizes) {
  const AtspConfig cfg;
  Eigen::MatrixXd one(1, 1);
  one << 7;
  AtspResult r = solveAtsp(one, AtspMode::kClosedTour, cfg);
  EXPECT_EQ(r.tour, std::vector<int>({0}));
  EXPECT_EQ(r.cost, 0);
  EXPECT_TRUE(r.optimal);
  Eigen::MatrixXd two(2, 2);
  two << 0, 3, 5, 0;
  r = solveAtsp(two, AtspMode::kClosedTour, cfg);
  EXPECT_EQ(r.tour, std::vector<int>({0, 1}));
  EXPECT_EQ(r.cost, 8);
  r = solveAtsp(two, AtspMode::kOpenPathFromFirst, cfg);
  EXPECT_EQ(r.cost, 3);
}

// Four nodes, one cheap directed cycle 0→2→1→3→0 (cost 1+1+1+1 = 4); its reverse 0→3→1→2→0
// costs 10+10+10+10 = 40 and every other Hamiltonian cycle uses at least one 10, so 4 is the
// optimum. Open path from 0: 0→2→1→3 costs 3.
TEST(Atsp, HandInstanceFourNodes) {
  Eigen::MatrixXd c(4, 4);
  c << 0, 10, 1, 10,   // from 0
      10, 0, 10, 1,    // from 1
      10, 1, 0, 10,    // from 2
      1, 10, 10, 0;    // from 3
  for (int exact : {12, 0}) {
    AtspConfig cfg = heuristicOnly(100);
    cfg.exact_max_nodes = exact;
    const AtspResult closed = solveAtsp(c, AtspMode::kClosedTour, cfg);
    EXPECT_EQ(closed.tour, std::vector<int>({0, 2, 1, 3}));
    EXPECT_EQ(closed.cost, 4);
    const AtspResult open = solveAtsp(c, AtspMode::kOpenPathFromFirst, cfg);
    EXPECT_EQ(open.tour, std::vector<int>({0, 2, 1, 3}));
    EXPECT_EQ(open.cost, 3);
  }
}

TEST(Atsp, HeldKarpEqualsBruteForce) {
  for (int n = 2; n <= 9; ++n) {
    for (uint64_t seed = 1; seed <= 5; ++seed) {
      const Eigen::MatrixXd c = randomMatrix(n, 1000 * n + seed);
      for (AtspMode mode : {AtspMode::kClosedTour, AtspMode::kOpenPathFromFirst}) {
        const AtspResult r = solveAtsp(c, mode, AtspConfig{});
        ASSERT_TRUE(r.ok) << r.message;
        expectValidTour(r.tour, n);
        EXPECT_TRUE(r.optimal);
        EXPECT_DOUBLE_EQ(r.cost, bruteForce(c, mode)) << "n=" << n << " seed=" << seed;
        EXPECT_DOUBLE_EQ(r.cost, atspTourCost(c, r.tour, mode));
      }
    }
  }
}

TEST(Atsp, HeuristicMatchesBruteForceOnTenNodes) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const Eigen::MatrixXd c = randomMatrix(10, 77 + seed);
    for (AtspMode mode : {AtspMode::kClosedTour, AtspMode::kOpenPathFromFirst}) {
      const double opt = bruteForce(c, mode);
      const AtspResult exact = solveAtsp(c, mode, AtspConfig{});
      EXPECT_DOUBLE_EQ(exact.cost, opt);
      const AtspResult h = solveAtsp(c, mode, heuristicOnly(2000, seed));
      ASSERT_TRUE(h.ok) << h.message;
      expectValidTour(h.tour, 10);
      EXPECT_FALSE(h.optimal);
      EXPECT_DOUBLE_EQ(h.cost, opt) << "seed=" << seed;
    }
  }
}

TEST(Atsp, HeuristicMatchesHeldKarpOnSixteenNodes) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const Eigen::MatrixXd c = randomMatrix(16, 500 + seed, 1000);
    AtspConfig exact;
    exact.exact_max_nodes = 16;
    const AtspResult opt = solveAtsp(c, AtspMode::kClosedTour, exact);
    ASSERT_TRUE(opt.optimal);
    const AtspResult h = solveAtsp(c, AtspMode::kClosedTour, heuristicOnly(5000, seed));
    EXPECT_DOUBLE_EQ(h.cost, opt.cost) << "seed=" << seed;
  }
}

TEST(Atsp, OpenPathEqualsClosedTourWithZeroReturnColumn) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    for (int exact : {12, 0}) {
      const Eigen::MatrixXd c = randomMatrix(11, 300 + seed);
      Eigen::MatrixXd zeroed = c;
      zeroed.col(0).setZero();
      AtspConfig cfg = heuristicOnly(1500, seed);
      cfg.exact_max_nodes = exact;
      const AtspResult open = solveAtsp(c, AtspMode::kOpenPathFromFirst, cfg);
      const AtspResult closed = solveAtsp(zeroed, AtspMode::kClosedTour, cfg);
      EXPECT_EQ(open.tour, closed.tour);
      EXPECT_DOUBLE_EQ(open.cost, closed.cost);
      // Already-zeroed input in open mode gives the same answer too.
      EXPECT_EQ(solveAtsp(zeroed, AtspMode::kOpenPathFromFirst, cfg).tour, open.tour);
    }
  }
}

TEST(Atsp, SameSeedSameTour) {
  const Eigen::MatrixXd c = randomMatrix(60, 42, 1000);
  const AtspResult a = solveAtsp(c, AtspMode::kClosedTour, heuristicOnly(3000, 7));
  const AtspResult b = solveAtsp(c, AtspMode::kClosedTour, heuristicOnly(3000, 7));
  expectValidTour(a.tour, 60);
  EXPECT_EQ(a.tour, b.tour);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.iterations, 3000);
}

// A time limit that passes inside the first local-search descent (1500 nodes: building the
// candidate lists alone outlasts 0.01 ms) ends the search there with a valid tour, no worse than the
// nearest-neighbour tour the descent starts from.
TEST(Atsp, TimeLimitInsideTheFirstDescentStillGivesAValidTour) {
  const int n = 1500;
  const Eigen::MatrixXd c = randomMatrix(n, 5, 1000);
  AtspConfig cfg;
  cfg.exact_max_nodes = 0;
  cfg.time_limit_ms = 0.01;
  const AtspResult r = solveAtsp(c, AtspMode::kClosedTour, cfg);
  ASSERT_TRUE(r.ok) << r.message;
  expectValidTour(r.tour, n);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_NE(r.message.find("stopped by time limit"), std::string::npos) << r.message;
  std::vector<int> nn{0};
  std::vector<char> used(n, 0);
  used[0] = 1;
  for (int step = 1; step < n; ++step) {
    int best = -1;
    for (int j = 0; j < n; ++j)
      if (!used[j] && (best < 0 || c(nn.back(), j) < c(nn.back(), best))) best = j;
    used[best] = 1;
    nn.push_back(best);
  }
  EXPECT_LE(r.cost, atspTourCost(c, nn, AtspMode::kClosedTour));
}

// Known optima from TSPLIB's solution list.
struct TsplibCase {
  const char* file;
  int n;
  double optimum;
};

void PrintTo(const TsplibCase& c, std::ostream* os) { *os << c.file << " (optimum " << c.optimum << ")"; }

class AtspTsplib : public ::testing::TestWithParam<TsplibCase> {};

TEST_P(AtspTsplib, HeuristicWithinOnePercent) {
  const TsplibCase& tc = GetParam();
  Eigen::MatrixXd c;
  std::string name, why;
  ASSERT_TRUE(readTsplibAtsp(kDataDir + tc.file, &c, &name, &why)) << why;
  ASSERT_EQ(c.rows(), tc.n);
  const AtspResult r = solveAtsp(c, AtspMode::kClosedTour, heuristicOnly(3000));
  ASSERT_TRUE(r.ok) << r.message;
  expectValidTour(r.tour, tc.n);
  EXPECT_GE(r.cost, tc.optimum);
  EXPECT_LE(r.cost, 1.01 * tc.optimum) << name << ": " << r.message;
}

INSTANTIATE_TEST_SUITE_P(Instances, AtspTsplib,
                         ::testing::Values(TsplibCase{"br17.atsp", 17, 39}, TsplibCase{"ftv33.atsp", 34, 1286},
                                           TsplibCase{"ftv38.atsp", 39, 1530},
                                           TsplibCase{"ftv70.atsp", 71, 1950}),
                         [](const auto& info) {
                           std::string s = info.param.file;
                           return s.substr(0, s.find('.'));
                         });

TEST(AtspTsplib, Br17ExactWithHeldKarp) {
  Eigen::MatrixXd c;
  std::string why;
  ASSERT_TRUE(readTsplibAtsp(kDataDir + "br17.atsp", &c, nullptr, &why)) << why;
  AtspConfig cfg;
  cfg.exact_max_nodes = 17;
  const AtspResult r = solveAtsp(c, AtspMode::kClosedTour, cfg);
  EXPECT_TRUE(r.optimal);
  EXPECT_EQ(r.cost, 39);
}

// ---------------------------------------------------------------------------------------------
// Reader.

class TsplibReader : public ::testing::Test {
 protected:
  std::string write(const std::string& file, const std::string& text) {
    const std::string path = ::testing::TempDir() + file;
    std::ofstream(path) << text;
    return path;
  }
  std::string readError(const std::string& path) {
    Eigen::MatrixXd c;
    std::string why;
    EXPECT_FALSE(readTsplibAtsp(path, &c, nullptr, &why));
    return why;
  }
};

TEST_F(TsplibReader, ReadsFtv33AndIgnoresDiagonal) {
  Eigen::MatrixXd c;
  std::string name, why;
  ASSERT_TRUE(readTsplibAtsp(kDataDir + "ftv33.atsp", &c, &name, &why)) << why;
  EXPECT_EQ(name, "ftv33");
  ASSERT_EQ(c.rows(), 34);
  ASSERT_EQ(c.cols(), 34);
  EXPECT_EQ(c(0, 0), 0);        // file says 100000000
  EXPECT_EQ(c(0, 1), 26);       // first row: 100000000 26 82 ...
  EXPECT_EQ(c(0, 2), 82);
  EXPECT_EQ(c(33, 32), 143);    // last row ends "... 243 143 0"
}

TEST_F(TsplibReader, NumbersMaySpanLinesAndShareTheSectionLine) {
  const std::string path = write("span.atsp",
                                 "NAME : span\nTYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
                                 "EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION 9999 1\n2 3 9999\n4 5 6 9999\n");
  Eigen::MatrixXd c;
  std::string name, why;
  ASSERT_TRUE(readTsplibAtsp(path, &c, &name, &why)) << why;
  EXPECT_EQ(name, "span");
  Eigen::MatrixXd expected(3, 3);
  expected << 0, 1, 2, 3, 0, 4, 5, 6, 0;
  EXPECT_EQ(c, expected);
}

TEST_F(TsplibReader, ErrorsNameFileLineAndExpectation) {
  const std::string head = "NAME: x\nTYPE: ATSP\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\n";
  std::string path = write("upper.atsp", "NAME: x\nTYPE: ATSP\nEDGE_WEIGHT_FORMAT: UPPER_ROW\n");
  EXPECT_EQ(readError(path), path + ":3: EDGE_WEIGHT_FORMAT is UPPER_ROW; only FULL_MATRIX is supported");

  path = write("short.atsp", head + "EDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1 2\nEOF\n");
  EXPECT_EQ(readError(path), path + ":6: EDGE_WEIGHT_SECTION has 3 numbers, expected 4 (DIMENSION 2)");

  path = write("long.atsp", head + "EDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1 2 0 7\n");
  EXPECT_EQ(readError(path), path + ":6: EDGE_WEIGHT_SECTION has 5 numbers, expected 4 (DIMENSION 2)");

  path = write("type.atsp", "NAME: x\nTYPE: HCP\n");
  EXPECT_EQ(readError(path), path + ":2: TYPE is HCP; only ATSP or TSP is supported");

  path = write("euc.atsp", "NAME: x\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: EUC_2D\n");
  EXPECT_EQ(readError(path), path + ":3: EDGE_WEIGHT_TYPE is EUC_2D; only EXPLICIT is supported");

  path = write("dim.atsp", "NAME: x\nDIMENSION: two\n");
  EXPECT_EQ(readError(path), path + ":2: DIMENSION is 'two'; expected an integer in [1, 100000]");

  path = write("nodim.atsp", "NAME: x\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n");
  EXPECT_EQ(readError(path), path + ":4: EDGE_WEIGHT_SECTION before DIMENSION; DIMENSION must come first");

  path = write("word.atsp", head + "EDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1\nNODE_COORD_SECTION\n");
  EXPECT_EQ(readError(path),
            path + ":8: NODE_COORD_SECTION is not supported; only EDGE_WEIGHT_SECTION (FULL_MATRIX) is read");

  path = write("nosection.atsp", head);
  EXPECT_EQ(readError(path), path + ":4: no EDGE_WEIGHT_SECTION found");

  EXPECT_EQ(readError("/nonexistent/x.atsp"), "/nonexistent/x.atsp: cannot open file");
}

}  // namespace
}  // namespace faep::tour
