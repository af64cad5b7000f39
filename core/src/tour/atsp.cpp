// ATSP solver: Held–Karp DP for small n, iterated local search (Or-opt + orientation-preserving
// 3-opt segment exchange, random segment-exchange kicks) above; TSPLIB FULL_MATRIX reader.
#include "faep/tour/atsp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>

namespace faep::tour {

bool AtspConfig::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (exact_max_nodes < 0 || exact_max_nodes > kAtspMaxExactNodes)
    return fail("exact_max_nodes must be in [0, " + std::to_string(kAtspMaxExactNodes) + "], got " +
                std::to_string(exact_max_nodes));
  if (!std::isfinite(time_limit_ms)) return fail("time_limit_ms must be finite");
  if (max_iterations < 0) return fail("max_iterations must be >= 0 (0 = automatic)");
  if (stall_iterations < 0) return fail("stall_iterations must be >= 0 (0 = automatic)");
  if (max_restarts < 1) return fail("max_restarts must be >= 1");
  if (neighbour_count < 1) return fail("neighbour_count must be >= 1");
  if (or_opt_max_segment < 1) return fail("or_opt_max_segment must be >= 1");
  return true;
}

double atspTourCost(const Eigen::MatrixXd& cost, const std::vector<int>& tour, AtspMode mode) {
  double sum = 0;
  for (size_t i = 0; i + 1 < tour.size(); ++i) sum += cost(tour[i], tour[i + 1]);
  if (mode == AtspMode::kClosedTour && tour.size() > 1) sum += cost(tour.back(), tour.front());
  return sum;
}

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Rotates a cyclic tour so that it starts at node 0.
std::vector<int> rotateToZero(std::vector<int> t) {
  auto it = std::find(t.begin(), t.end(), 0);
  std::rotate(t.begin(), it, t.end());
  return t;
}

// Held–Karp: dp[S][j] = cheapest path 0 → ... → j visiting exactly the nodes in S (bits for
// nodes 1..n-1), j ∈ S. Closed tour cost = min_j dp[full][j] + c(j, 0).
std::vector<int> heldKarp(const Eigen::MatrixXd& c) {
  const int n = static_cast<int>(c.rows());
  const int m = n - 1;
  const size_t nsets = size_t{1} << m;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dp(nsets * m, inf);
  std::vector<uint8_t> parent(nsets * m, 0);
  for (int j = 0; j < m; ++j) dp[(size_t{1} << j) * m + j] = c(0, j + 1);
  for (size_t s = 1; s < nsets; ++s) {
    for (int j = 0; j < m; ++j) {
      if (!(s & (size_t{1} << j))) continue;
      const double base = dp[s * m + j];
      if (base == inf) continue;
      for (int k = 0; k < m; ++k) {
        if (s & (size_t{1} << k)) continue;
        const size_t t = s | (size_t{1} << k);
        const double v = base + c(j + 1, k + 1);
        if (v < dp[t * m + k]) {
          dp[t * m + k] = v;
          parent[t * m + k] = static_cast<uint8_t>(j);
        }
      }
    }
  }
  const size_t full = nsets - 1;
  int last = 0;
  double best = inf;
  for (int j = 0; j < m; ++j) {
    const double v = dp[full * m + j] + c(j + 1, 0);
    if (v < best) best = v, last = j;
  }
  std::vector<int> rev;
  size_t s = full;
  int j = last;
  while (true) {
    rev.push_back(j + 1);
    const size_t prev = s & ~(size_t{1} << j);
    if (prev == 0) break;
    j = parent[s * m + j];
    s = prev;
  }
  std::vector<int> tour{0};
  tour.insert(tour.end(), rev.rbegin(), rev.rend());
  return tour;
}

// Iterated local search on a closed ATSP tour. Every move is the orientation-preserving
// 3-exchange: removing (a,b), (c,d), (e,f) with the cycle a→[b..c]→[d..e]→[f..a] and adding
// (a,d), (e,b), (c,f), i.e. swapping two consecutive segments; no segment is ever reversed, so
// the O(1) gain is exact for asymmetric costs. Or-opt is the case where one segment has 1–3 nodes.
class LocalSearch {
 public:
  LocalSearch(const Eigen::MatrixXd& c, const AtspConfig& cfg)
      : c_(c), n_(static_cast<int>(c.rows())), cfg_(cfg), pos_(n_), queued_(n_, 0) {
    const int k = std::min(cfg.neighbour_count, n_ - 1);
    out_.resize(n_);
    in_.resize(n_);
    std::vector<int> idx;
    for (int a = 0; a < n_; ++a) {
      idx.clear();
      for (int j = 0; j < n_; ++j)
        if (j != a) idx.push_back(j);
      auto by_out = [&](int x, int y) { return c_(a, x) < c_(a, y) || (c_(a, x) == c_(a, y) && x < y); };
      std::partial_sort(idx.begin(), idx.begin() + k, idx.end(), by_out);
      out_[a].assign(idx.begin(), idx.begin() + k);
      auto by_in = [&](int x, int y) { return c_(x, a) < c_(y, a) || (c_(x, a) == c_(y, a) && x < y); };
      std::partial_sort(idx.begin(), idx.begin() + k, idx.end(), by_in);
      in_[a].assign(idx.begin(), idx.begin() + k);
    }
    double scale = 0;
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j)
        if (i != j) scale = std::max(scale, std::abs(c_(i, j)));
    eps_ = 1e-12 * std::max(1.0, scale) * n_;
  }

  void setTour(const std::vector<int>& t) {
    t_ = t;
    for (int i = 0; i < n_; ++i) pos_[t_[i]] = i;
    cost_ = 0;
    for (int i = 0; i < n_; ++i) cost_ += c_(t_[i], t_[(i + 1) % n_]);
  }
  const std::vector<int>& tour() const { return t_; }
  double cost() const { return cost_; }

  // Descends to a local optimum, starting from the queued nodes (all nodes if none queued).
  // Returns false, leaving a valid tour, when out_of_time() said so (asked every 16 nodes, so a
  // long descent on a large instance ends within its time limit).
  template <class OutOfTime>
  bool optimize(const OutOfTime& out_of_time) {
    if (queue_.empty())
      for (int v : t_) push(v);
    for (int popped = 0; !queue_.empty(); ++popped) {
      if ((popped & 15) == 15 && out_of_time()) {
        for (int v : queue_) queued_[v] = 0;
        queue_.clear();
        return false;
      }
      const int a = queue_.front();
      queue_.pop_front();
      queued_[a] = 0;
      while (tryOrOpt(a) || tryExchange(a)) {
      }
    }
    return true;
  }

  // Random segment exchange with both segments at most 50 nodes long (a "double bridge" that
  // keeps orientation; local, so the following descent stays cheap).
  void kick(std::mt19937_64& rng) {
    const int max_len = std::max(1, std::min(50, (n_ - 1) / 3));
    std::uniform_int_distribution<int> pick_node(0, n_ - 1), pick_len(1, max_len);
    const int i = pick_node(rng);
    const int l1 = pick_len(rng), l2 = pick_len(rng);
    const int a = t_[i];
    const int c = t_[(i + l1) % n_];
    const int e = t_[(i + l1 + l2) % n_];
    cost_ -= gain(a, c, e);
    apply(a, c, e);
  }

  // Exact cost recomputation (removes drift from incremental updates).
  void resync() { setTour(t_); }

 private:
  int succ(int v) const { return t_[pos_[v] + 1 == n_ ? 0 : pos_[v] + 1]; }
  int pred(int v) const { return t_[pos_[v] == 0 ? n_ - 1 : pos_[v] - 1]; }
  // Position of v counted forward from `from` (0 for from itself).
  int rel(int from, int v) const {
    const int r = pos_[v] - pos_[from];
    return r < 0 ? r + n_ : r;
  }
  void push(int v) {
    if (!queued_[v]) queued_[v] = 1, queue_.push_back(v);
  }

  // Gain of the segment exchange (a,c,e), b = succ a, d = succ c, f = succ e.
  double gain(int a, int c, int e) const {
    const int b = succ(a), d = succ(c), f = succ(e);
    return c_(a, b) + c_(c, d) + c_(e, f) - c_(a, d) - c_(e, b) - c_(c, f);
  }

  // Requires 1 <= rel(a,c) < rel(a,e) <= n-1. New order from a: a, d..e, b..c, f..pred(a).
  void apply(int a, int c, int e) {
    const int b = succ(a), d = succ(c), f = succ(e);
    const int ia = pos_[a], rc = rel(a, c), re = rel(a, e);
    scratch_.resize(n_);
    int w = 0;
    scratch_[w++] = a;
    for (int r = rc + 1; r <= re; ++r) scratch_[w++] = t_[(ia + r) % n_];
    for (int r = 1; r <= rc; ++r) scratch_[w++] = t_[(ia + r) % n_];
    for (int r = re + 1; r < n_; ++r) scratch_[w++] = t_[(ia + r) % n_];
    t_.swap(scratch_);
    for (int i = 0; i < n_; ++i) pos_[t_[i]] = i;
    for (int v : {a, b, c, d, e, f}) push(v);
  }

  // Moves a segment of 1..or_opt_max_segment nodes that starts or ends at `v` to the best
  // place between two consecutive nodes (without reversing it).
  bool tryOrOpt(int v) {
    const int max_len = std::min(cfg_.or_opt_max_segment, n_ - 2);
    for (int len = 1; len <= max_len; ++len) {
      for (int side = 0; side < 2; ++side) {
        if (len == 1 && side == 1) break;
        // Segment s..s_end of `len` nodes: starts at v (side 0) or ends at v (side 1).
        int s = v, s_end = v;
        if (side == 0)
          for (int i = 1; i < len; ++i) s_end = succ(s_end);
        else
          for (int i = 1; i < len; ++i) s = pred(s);
        const int p = pred(s), q = succ(s_end);
        const double removed = c_(p, s) + c_(s_end, q) - c_(p, q);
        if (removed <= eps_) continue;
        double best = eps_;
        int best_x = -1;
        // x walks q .. pred(p); inserting between x and succ(x).
        for (int x = q; x != p; x = succ(x)) {
          const int y = succ(x);
          const double g = removed + c_(x, y) - c_(x, s) - c_(s_end, y);
          if (g > best) best = g, best_x = x;
        }
        if (best_x >= 0) {
          cost_ -= best;
          apply(p, s_end, best_x);
          return true;
        }
      }
    }
    return false;
  }

  // Segment exchange where (a,d) is a candidate edge of a and (e,b) or (c,f) is a candidate edge.
  bool tryExchange(int a) {
    const int b = succ(a);
    for (int d : out_[a]) {
      const double g1 = c_(a, b) - c_(a, d);
      if (g1 <= eps_) break;
      if (d == b) continue;
      const int c = pred(d);
      const int rd = rel(a, d);
      const double g2base = g1 + c_(c, d);
      for (int e : in_[b]) {
        const double g2 = g2base - c_(e, b);
        if (g2 <= eps_) break;
        if (e == a || rel(a, e) < rd) continue;
        const int f = succ(e);
        const double g = g2 + c_(e, f) - c_(c, f);
        if (g > eps_) {
          cost_ -= g;
          apply(a, c, e);
          return true;
        }
      }
      for (int f : out_[c]) {
        const double g2 = g2base - c_(c, f);
        if (g2 <= eps_) break;
        const int rf = f == a ? n_ : rel(a, f);
        if (rf < rd + 1) continue;
        const int e = pred(f);
        const double g = g2 + c_(e, f) - c_(e, b);
        if (g > eps_) {
          cost_ -= g;
          apply(a, c, e);
          return true;
        }
      }
    }
    return false;
  }

  const Eigen::MatrixXd& c_;
  const int n_;
  const AtspConfig& cfg_;
  std::vector<std::vector<int>> out_, in_;
  std::vector<int> t_, pos_, scratch_;
  std::vector<char> queued_;
  std::deque<int> queue_;
  double cost_ = 0;
  double eps_ = 0;
};

// Nearest-neighbour construction from `start`; with `noise` > 0 it picks the second-cheapest
// successor with that probability (randomized restarts).
std::vector<int> nearestNeighbour(const Eigen::MatrixXd& c, int start, double noise, std::mt19937_64& rng) {
  const int n = static_cast<int>(c.rows());
  std::vector<char> used(n, 0);
  std::vector<int> t{start};
  used[start] = 1;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int step = 1; step < n; ++step) {
    const int cur = t.back();
    int b1 = -1, b2 = -1;
    for (int j = 0; j < n; ++j) {
      if (used[j]) continue;
      if (b1 < 0 || c(cur, j) < c(cur, b1)) {
        b2 = b1, b1 = j;
      } else if (b2 < 0 || c(cur, j) < c(cur, b2)) {
        b2 = j;
      }
    }
    const int next = (b2 >= 0 && noise > 0 && u(rng) < noise) ? b2 : b1;
    used[next] = 1;
    t.push_back(next);
  }
  return t;
}

struct HeuristicOutcome {
  std::vector<int> tour;
  int iterations = 0;
  int runs = 0;
  bool stopped_by_time = false;
};

HeuristicOutcome iteratedLocalSearch(const Eigen::MatrixXd& c, const AtspConfig& cfg, Clock::time_point t0) {
  const int n = static_cast<int>(c.rows());
  const int max_iter = cfg.max_iterations > 0 ? cfg.max_iterations : 2000 + 100 * n;
  const int stall = cfg.stall_iterations > 0 ? cfg.stall_iterations : std::max(500, 20 * n);
  std::mt19937_64 rng(cfg.seed);
  LocalSearch ls(c, cfg);
  HeuristicOutcome out;
  double best = std::numeric_limits<double>::infinity();
  auto out_of_time = [&] { return cfg.time_limit_ms > 0 && msSince(t0) >= cfg.time_limit_ms; };

  for (int run = 0; run < cfg.max_restarts; ++run) {
    if (run > 0 && (out.iterations >= max_iter || out_of_time())) break;
    ++out.runs;
    if (run == 0) {
      ls.setTour(nearestNeighbour(c, 0, 0.0, rng));
    } else {
      std::uniform_int_distribution<int> pick(0, n - 1);
      ls.setTour(nearestNeighbour(c, pick(rng), 0.2, rng));
    }
    if (!ls.optimize(out_of_time)) out.stopped_by_time = true;
    ls.resync();
    std::vector<int> cur = ls.tour();
    double cur_cost = ls.cost();
    if (cur_cost < best) best = cur_cost, out.tour = cur;
    int since_improvement = 0;
    while (!out.stopped_by_time && since_improvement < stall && out.iterations < max_iter) {
      if (out_of_time()) {
        out.stopped_by_time = true;
        break;
      }
      ++out.iterations;
      ls.kick(rng);
      if (!ls.optimize(out_of_time)) out.stopped_by_time = true;  // the trial below is still a valid tour
      const double trial = ls.cost();
      const double tol = 1e-9 * std::max(1.0, std::abs(cur_cost));
      if (trial <= cur_cost + tol) {
        // Accept improvements and sideways moves (sideways helps on plateaus, e.g. br17's
        // many zero-cost edges); only a strict improvement resets the stall counter.
        since_improvement = trial < cur_cost - tol ? 0 : since_improvement + 1;
        ls.resync();
        cur = ls.tour();
        cur_cost = ls.cost();
        if (cur_cost < best) best = cur_cost, out.tour = cur;
      } else {
        ++since_improvement;
        ls.setTour(cur);
      }
    }
    if (out.stopped_by_time) break;
  }
  out.tour = rotateToZero(out.tour);
  return out;
}

}  // namespace

AtspResult solveAtsp(const Eigen::MatrixXd& cost, AtspMode mode, const AtspConfig& config) {
  const auto t0 = Clock::now();
  AtspResult r;
  std::string why;
  if (!config.IsValid(&why)) {
    r.message = "invalid config: " + why;
    return r;
  }
  const int n = static_cast<int>(cost.rows());
  if (n < 1 || cost.cols() != cost.rows()) {
    r.message = "cost matrix must be square with n >= 1, got " + std::to_string(cost.rows()) + "x" +
                std::to_string(cost.cols());
    return r;
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (i != j && !std::isfinite(cost(i, j))) {
        r.message = "cost(" + std::to_string(i) + ", " + std::to_string(j) + ") is not finite";
        return r;
      }
  r.ok = true;

  // Open path from node 0 == closed tour where returning to 0 is free.
  Eigen::MatrixXd closed = cost;
  if (mode == AtspMode::kOpenPathFromFirst) closed.col(0).setZero();

  if (n <= 3 || n <= config.exact_max_nodes) {
    if (n == 1) {
      r.tour = {0};
    } else if (n == 2) {
      r.tour = {0, 1};
    } else {
      r.tour = heldKarp(closed);
    }
    r.optimal = true;
    r.message = n <= 2 ? "trivial" : "held-karp (exact)";
  } else {
    const HeuristicOutcome h = iteratedLocalSearch(closed, config, t0);
    r.tour = h.tour;
    r.iterations = h.iterations;
    std::ostringstream msg;
    msg << "iterated local search: " << h.runs << " run(s), " << h.iterations << " kicks, stopped by "
        << (h.stopped_by_time ? "time limit" : "iteration caps");
    r.message = msg.str();
  }
  r.cost = atspTourCost(cost, r.tour, mode);
  r.elapsed_ms = msSince(t0);
  return r;
}

// ---------------------------------------------------------------------------------------------
// TSPLIB reader.

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string upper(std::string s) {
  for (auto& ch : s) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return s;
}

}  // namespace

bool readTsplibAtsp(const std::string& path, Eigen::MatrixXd* cost, std::string* name, std::string* why) {
  auto fail = [&](int line, const std::string& what) {
    if (why) *why = path + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what;
    return false;
  };
  std::ifstream in(path);
  if (!in) return fail(0, "cannot open file");

  std::string line, file_name;
  int line_no = 0, dim = -1, section_line = 0;
  std::string type, weight_type, weight_format;
  std::vector<double> numbers;
  bool in_section = false;

  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty()) continue;
    if (in_section) {
      std::istringstream ss(t);
      std::string tok;
      bool keyword = false;
      while (ss >> tok) {
        char* end = nullptr;
        const double v = std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end != '\0') {
          keyword = true;
          break;
        }
        if (!std::isfinite(v)) return fail(line_no, "EDGE_WEIGHT_SECTION entry '" + tok + "' is not finite");
        numbers.push_back(v);
      }
      if (!keyword) continue;
      in_section = false;
      if (upper(tok) == "EOF") break;
      // Another keyword after the matrix: fall through and parse it as a header line.
      if (upper(tok).find("SECTION") != std::string::npos && upper(tok) != "EDGE_WEIGHT_SECTION")
        return fail(line_no, tok + " is not supported; only EDGE_WEIGHT_SECTION (FULL_MATRIX) is read");
    }
    if (upper(t) == "EOF") break;
    // "KEY : VALUE" or "KEY: VALUE" or a section keyword.
    std::string key, value;
    const auto colon = t.find(':');
    if (colon == std::string::npos) {
      std::istringstream ss(t);
      ss >> key;
      std::getline(ss, value);
    } else {
      key = trim(t.substr(0, colon));
      value = t.substr(colon + 1);
    }
    key = upper(key);
    value = trim(value);
    if (key == "EDGE_WEIGHT_SECTION") {
      if (dim < 0) return fail(line_no, "EDGE_WEIGHT_SECTION before DIMENSION; DIMENSION must come first");
      if (weight_type.empty()) return fail(line_no, "EDGE_WEIGHT_SECTION without EDGE_WEIGHT_TYPE; expected EXPLICIT");
      if (weight_format.empty())
        return fail(line_no, "EDGE_WEIGHT_SECTION without EDGE_WEIGHT_FORMAT; expected FULL_MATRIX");
      if (!numbers.empty()) return fail(line_no, "second EDGE_WEIGHT_SECTION");
      section_line = line_no;
      in_section = true;
      // Numbers may follow on the same line.
      std::istringstream ss(value);
      std::string tok;
      while (ss >> tok) {
        char* end = nullptr;
        const double v = std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end != '\0')
          return fail(line_no, "EDGE_WEIGHT_SECTION entry '" + tok + "' is not a number");
        numbers.push_back(v);
      }
    } else if (key == "NAME") {
      file_name = value;
    } else if (key == "TYPE") {
      const std::string v = upper(value);
      if (v != "ATSP" && v != "TSP") return fail(line_no, "TYPE is " + value + "; only ATSP or TSP is supported");
      type = v;
    } else if (key == "DIMENSION") {
      char* end = nullptr;
      const long d = std::strtol(value.c_str(), &end, 10);
      if (value.empty() || *end != '\0' || d < 1 || d > 100000)
        return fail(line_no, "DIMENSION is '" + value + "'; expected an integer in [1, 100000]");
      dim = static_cast<int>(d);
    } else if (key == "EDGE_WEIGHT_TYPE") {
      if (upper(value) != "EXPLICIT")
        return fail(line_no, "EDGE_WEIGHT_TYPE is " + value + "; only EXPLICIT is supported");
      weight_type = value;
    } else if (key == "EDGE_WEIGHT_FORMAT") {
      if (upper(value) != "FULL_MATRIX")
        return fail(line_no, "EDGE_WEIGHT_FORMAT is " + value + "; only FULL_MATRIX is supported");
      weight_format = value;
    } else if (key == "COMMENT" || key == "CAPACITY" || key == "DISPLAY_DATA_TYPE" ||
               key == "NODE_COORD_TYPE") {
      // Informational; ignored.
    } else if (key.find("SECTION") != std::string::npos) {
      return fail(line_no, key + " is not supported; only EDGE_WEIGHT_SECTION (FULL_MATRIX) is read");
    } else {
      return fail(line_no, "unknown keyword '" + key + "'");
    }
  }
  if (section_line == 0) return fail(line_no, "no EDGE_WEIGHT_SECTION found");
  const long expected = static_cast<long>(dim) * dim;
  if (static_cast<long>(numbers.size()) != expected)
    return fail(section_line, "EDGE_WEIGHT_SECTION has " + std::to_string(numbers.size()) + " numbers, expected " +
                                  std::to_string(expected) + " (DIMENSION " + std::to_string(dim) + ")");
  Eigen::MatrixXd m(dim, dim);
  for (int i = 0; i < dim; ++i)
    for (int j = 0; j < dim; ++j) m(i, j) = i == j ? 0.0 : numbers[static_cast<size_t>(i) * dim + j];
  if (cost) *cost = std::move(m);
  if (name) *name = file_name;
  return true;
}

}  // namespace faep::tour
