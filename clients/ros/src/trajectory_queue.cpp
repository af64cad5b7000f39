// The bridge's trajectory queue, sampling and hand-over measure (trajectory_queue.h).
#include "faep/ros/trajectory_queue.h"

#include <algorithm>
#include <cmath>

namespace faep::rosbridge {
namespace {

// Stamps within this count as reached: the server's tolerance (core/include/faep/common/stamps.h;
// the bridge does not build against the planner's headers).
constexpr double kStampToleranceS = 1e-6;
bool stampReached(double t, double deadline) { return t >= deadline - kStampToleranceS; }

Eigen::Vector3d vec(const json& a) { return {a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>()}; }

Setpoint at(const json& s) {
  Setpoint x;
  x.p = vec(s.at("p"));
  x.v = vec(s.at("v"));
  if (s.contains("a")) x.a = vec(s.at("a"));
  x.yaw = s.at("yaw").get<double>();
  x.yaw_rate = s.at("yaw_rate").get<double>();
  return x;
}

double activationOf(const json& traj) {
  return traj.value("activation_stamp", traj.value("start_stamp", 0.0));
}

}  // namespace

Setpoint sampleTrajectory(const json& traj, double t) {
  const json& samples = traj.at("samples");
  if (samples.empty()) return {};
  if (t <= samples.front().at("t").get<double>()) return at(samples.front());
  if (t >= samples.back().at("t").get<double>()) {  // the hold after the end
    Setpoint sp = at(samples.back());
    sp.v.setZero();
    sp.a.setZero();
    sp.yaw_rate = 0.0;
    return sp;
  }
  // Samples are evenly spaced: find the bracket by bisection all the same (robust to rounding).
  size_t lo = 0, hi = samples.size() - 1;
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    (samples[mid].at("t").get<double>() <= t ? lo : hi) = mid;
  }
  const Setpoint a = at(samples[lo]), b = at(samples[hi]);
  const double ta = samples[lo].at("t").get<double>(), tb = samples[hi].at("t").get<double>();
  const double s = tb > ta ? (t - ta) / (tb - ta) : 0.0;
  Setpoint sp;
  sp.p = a.p + s * (b.p - a.p);
  sp.v = a.v + s * (b.v - a.v);
  sp.a = a.a + s * (b.a - a.a);
  sp.yaw = a.yaw + s * (b.yaw - a.yaw);
  sp.yaw_rate = a.yaw_rate + s * (b.yaw_rate - a.yaw_rate);
  return sp;
}

HandoverJump handoverJump(const Setpoint& old_sp, const Setpoint& next_sp) {
  HandoverJump j;
  j.dp_m = (next_sp.p - old_sp.p).norm();
  j.dv_mps = (next_sp.v - old_sp.v).norm();
  j.da_mps2 = (next_sp.a - old_sp.a).norm();
  j.dyaw_rad = std::fabs(std::remainder(next_sp.yaw - old_sp.yaw, 2.0 * M_PI));  // yaw is unwrapped
  j.dyaw_rate_radps = std::fabs(next_sp.yaw_rate - old_sp.yaw_rate);
  return j;
}

HandoverJump handoverJump(const json& old_traj, const json& next_traj, double t) {
  return handoverJump(sampleTrajectory(old_traj, t), sampleTrajectory(next_traj, t));
}

void HandoverStats::add(const HandoverJump& j) {
  for (double HandoverJump::*q : {&HandoverJump::dp_m, &HandoverJump::dv_mps, &HandoverJump::da_mps2,
                                  &HandoverJump::dyaw_rad, &HandoverJump::dyaw_rate_radps})
    max.*q = std::max(max.*q, j.*q);
  ++count;
}

void TrajectoryQueue::push(json traj, double now) {
  const double activation = activationOf(traj);
  while (!pending_.empty() && pending_.back().activation_s >= activation) {
    pending_.pop_back();
    ++stats_.superseded;
  }
  // Came after its activation while another is flown: the stream followed the old one up to now.
  const bool late = !current_.is_null() && now > activation + kStampToleranceS;
  if (late) ++stats_.late;
  pending_.push_back({activation, late ? now : activation, std::move(traj)});
}

const json* TrajectoryQueue::advance(double t) {
  while (!pending_.empty() && stampReached(t, pending_.front().activation_s)) {
    Pending& next = pending_.front();
    if (!current_.is_null()) stats_.add(handoverJump(current_, next.traj, next.switch_s));
    current_ = std::move(next.traj);
    pending_.pop_front();
  }
  return current();
}

const json* TrajectoryQueue::newest() const { return pending_.empty() ? current() : &pending_.back().traj; }

}  // namespace faep::rosbridge
