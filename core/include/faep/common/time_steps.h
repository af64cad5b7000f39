// Bounded loops over time: the sample times of `for (t = t0; t < t1; t += dt)`, accumulated exactly
// as that loop would (so results do not change), but ending when t stops advancing (stamps of
// 1e15 s, where t + 0.05 == t) and after at most max_count samples (durations of 1e150 s).
#pragma once

#include <cstdint>

namespace faep {

// Default cap of forEachTime: a million samples, about a second of collision checks.
constexpr int64_t kMaxTimeSamples = 1000000;

// Calls f(t) for each sample time; stops early when f returns false (then returns false).
template <class F>
bool forEachTime(double t0, double t1, double dt, F&& f, int64_t max_count = kMaxTimeSamples) {
  if (!(dt > 0)) return true;
  int64_t n = 0;
  for (double t = t0; t < t1 && n < max_count; ++n) {
    if (!f(t)) return false;
    const double next = t + dt;
    if (!(next > t)) break;  // no longer advances: the remaining samples would all be t
    t = next;
  }
  return true;
}

}  // namespace faep
