// Stage timings: a monotonic stopwatch and per-stage statistics (mean, p95, max in ms).
#pragma once

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace faep {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double elapsedMs() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }
  void restart() { start_ = std::chrono::steady_clock::now(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

// Timings of one planning call, stage name -> milliseconds.
using StageTimes = std::map<std::string, double>;

struct StageStats {
  double mean_ms = 0.0;
  double p95_ms = 0.0;
  double max_ms = 0.0;
  int count = 0;
};

// Collects samples per stage over a run and summarises them.
class StageTimingLog {
 public:
  void add(const StageTimes& times);
  void add(const std::string& stage, double ms) { samples_[stage].push_back(ms); }
  void merge(const StageTimingLog& other) {
    for (const auto& [stage, v] : other.samples_) samples_[stage].insert(samples_[stage].end(), v.begin(), v.end());
  }
  std::map<std::string, StageStats> summary() const;
  // Each stage's most recent sample (the live viewer's "last plan" table).
  StageTimes latest() const;

 private:
  std::map<std::string, std::vector<double>> samples_;
};

}  // namespace faep
