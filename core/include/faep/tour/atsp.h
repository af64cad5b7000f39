// Asymmetric TSP solver used to order frontiers (FUEL §3.5 solves this with LKH; this is our own):
// exact Held–Karp DP for small instances, iterated orientation-preserving local search above.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace faep::tour {

// Largest instance Held–Karp accepts: 2^(n-1)·n doubles (≈ 19 MB at 18 nodes).
constexpr int kAtspMaxExactNodes = 18;

struct AtspConfig {
  // Instances with at most this many nodes are solved exactly (Held–Karp, O(2^n n^2)).
  // 0 forces the heuristic for every n > 3. At most kAtspMaxExactNodes.
  int exact_max_nodes = 12;
  // Wall-clock budget of the heuristic in milliseconds; <= 0 disables it (iteration caps only).
  // With a time limit the result may differ between machines of different speed; with
  // time_limit_ms <= 0 the result depends only on the instance, the seed and the caps.
  double time_limit_ms = 50;
  // Seed of the heuristic's std::mt19937_64 (constructions and kicks).
  uint64_t seed = 1;
  // Total number of perturbation kicks of the iterated local search over all restarts;
  // 0 = automatic: 2000 + 100·n.
  int max_iterations = 0;
  // Number of kicks without improvement after which a run restarts from a new randomized
  // construction; 0 = automatic: max(500, 20·n).
  int stall_iterations = 0;
  // Maximum number of runs (first one from nearest neighbour, the others randomized).
  int max_restarts = 8;
  // Length of the candidate lists (k cheapest successors / predecessors of each node).
  int neighbour_count = 10;
  // Longest segment the Or-opt move relocates, in nodes.
  int or_opt_max_segment = 3;

  bool IsValid(std::string* error) const;
};

enum class AtspMode {
  // Cycle through all nodes; cost includes the edge back to the first node.
  kClosedTour,
  // Path starting at node 0, visiting every node, ending anywhere (column 0 is ignored; FUEL
  // encodes the same by zeroing column 0 of a closed-tour matrix).
  kOpenPathFromFirst,
};

struct AtspResult {
  // Node indices, tour[0] == 0, each node once. Empty if the input was invalid.
  std::vector<int> tour;
  // Closed tour: sum including the return edge; open path: sum of the n-1 path edges.
  double cost = 0;
  // True when the tour is proven optimal (exact DP or n <= 3).
  bool optimal = false;
  // Perturbation kicks done by the heuristic (0 for the exact solver).
  int iterations = 0;
  // Wall-clock time spent in solveAtsp, milliseconds.
  double elapsed_ms = 0;
  // How it ended: solver used and the reason it stopped, or the input error.
  std::string message;
  // False if the input matrix or config was rejected (then tour is empty).
  bool ok = false;
};

// cost(i, j) = cost of going from node i to node j; the diagonal is ignored. Must be square
// with finite entries and n >= 1.
AtspResult solveAtsp(const Eigen::MatrixXd& cost, AtspMode mode, const AtspConfig& config);

// Cost of visiting `tour` in order (closed: plus the return edge). Diagonal never used.
double atspTourCost(const Eigen::MatrixXd& cost, const std::vector<int>& tour, AtspMode mode);

// Reads a TSPLIB file with TYPE ATSP (or TSP), EDGE_WEIGHT_TYPE EXPLICIT and
// EDGE_WEIGHT_FORMAT FULL_MATRIX. On failure returns false and says why in `why`
// ("path:line: what was found; what was expected").
bool readTsplibAtsp(const std::string& path, Eigen::MatrixXd* cost, std::string* name, std::string* why);

}  // namespace faep::tour
