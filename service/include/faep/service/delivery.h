// The live delivery time from the vehicle's reports (odometry's `trajectory_received`): how long
// trajectories took from the server's send to the vehicle's read, on the vehicle's clock, and the
// delivery time a live session charges from that (PROTOCOL.md, "live"). Not here: sockets, JSON.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>

namespace faep::service {

class DeliveryEstimator {
 public:
  // Sent trajectories remembered for reports, and reported lags the estimate looks back over.
  static constexpr size_t kSentWindow = 64;
  static constexpr size_t kLagWindow = 32;
  // The charged delivery time is kLagFactor x the largest recent lag: a trajectory sent with half
  // of it left (the withdraw rule) still has 1.5 x that lag before its activation.
  static constexpr double kLagFactor = 3.0;

  // floor_s: the configured delivery time (sim.live_delivery_s); cap_s: the most ever charged.
  DeliveryEstimator(double floor_s, double cap_s) : floor_s_(floor_s), cap_s_(cap_s) {}

  // Trajectory `id` was sent when the live clock read `clock_s`; it activates at `activation_s`.
  void sent(int64_t id, double clock_s, double activation_s);
  // The vehicle read trajectory `id` at `stamp_s` on its clock. The first report of an id counts;
  // repeats and ids no longer (or never) remembered are ignored. Returns whether it counted.
  bool received(int64_t id, double stamp_s);

  // max(floor, kLagFactor x the largest of the last kLagWindow lags), at most cap.
  double deliveryS() const;
  double lagMaxS() const;     // the largest lag in the window (0 before any report)
  int lateArrivals() const { return late_arrivals_; }  // reports after their activation
  int reports() const { return reports_; }

 private:
  struct Sent {
    int64_t id;
    double clock_s, activation_s;
    bool reported;
  };
  double floor_s_, cap_s_;
  std::deque<Sent> sent_;
  std::deque<double> lags_;
  int late_arrivals_ = 0, reports_ = 0;
};

}  // namespace faep::service
