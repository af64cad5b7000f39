// Stage timing statistics.
#include "faep/common/timing.h"

#include <algorithm>
#include <cmath>

namespace faep {

void StageTimingLog::add(const StageTimes& times) {
  for (const auto& [stage, ms] : times) samples_[stage].push_back(ms);
}

StageTimes StageTimingLog::latest() const {
  StageTimes out;
  for (const auto& [stage, values] : samples_)
    if (!values.empty()) out[stage] = values.back();
  return out;
}

std::map<std::string, StageStats> StageTimingLog::summary() const {
  std::map<std::string, StageStats> out;
  for (const auto& [stage, values] : samples_) {
    if (values.empty()) continue;
    std::vector<double> v = values;
    std::sort(v.begin(), v.end());
    StageStats s;
    s.count = static_cast<int>(v.size());
    double sum = 0;
    for (double x : v) sum += x;
    s.mean_ms = sum / v.size();
    // Nearest-rank percentile.
    const size_t rank = static_cast<size_t>(std::ceil(0.95 * v.size()));
    s.p95_ms = v[std::max<size_t>(rank, 1) - 1];
    s.max_ms = v.back();
    out[stage] = s;
  }
  return out;
}

}  // namespace faep
