// Comparing stamps: clients send them rounded (ROS: to the nanosecond), and the policy's times
// (activations, thresholds) are sums of whole frames; a time reached within kStampToleranceS counts
// as reached, so a decision does not hang on the last bit of a stamp.
#pragma once

namespace faep {

constexpr double kStampToleranceS = 1e-6;

// Whether time t has reached deadline (within kStampToleranceS).
inline bool stampReached(double t, double deadline) { return t >= deadline - kStampToleranceS; }

}  // namespace faep
