// Summary statistics of repeated runs (the benchmark table's Avg, Std, Max, Min).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace faep {

struct SummaryStats {
  int count = 0;
  double mean = 0.0;
  // Sample standard deviation (denominator n - 1); 0 when fewer than two values.
  double std_dev = 0.0;
  double max = 0.0;
  double min = 0.0;
};

inline SummaryStats summarize(const std::vector<double>& values) {
  SummaryStats s;
  s.count = static_cast<int>(values.size());
  if (values.empty()) return s;
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / values.size();
  double sq = 0.0;
  for (double v : values) sq += (v - s.mean) * (v - s.mean);
  s.std_dev = values.size() > 1 ? std::sqrt(sq / (values.size() - 1)) : 0.0;
  s.max = *std::max_element(values.begin(), values.end());
  s.min = *std::min_element(values.begin(), values.end());
  return s;
}

}  // namespace faep
