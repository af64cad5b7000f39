// DeliveryEstimator (delivery.h): sent trajectories, the vehicle's read reports, the charged
// delivery time.
#include "faep/service/delivery.h"

#include <algorithm>

#include "faep/common/stamps.h"

namespace faep::service {

void DeliveryEstimator::sent(int64_t id, double clock_s, double activation_s) {
  sent_.push_back({id, clock_s, activation_s, false});
  if (sent_.size() > kSentWindow) sent_.pop_front();
}

bool DeliveryEstimator::received(int64_t id, double stamp_s) {
  auto it = std::find_if(sent_.begin(), sent_.end(), [id](const Sent& s) { return s.id == id; });
  if (it == sent_.end() || it->reported) return false;
  it->reported = true;
  ++reports_;
  // A vehicle clock behind the live clock's estimate gives a negative lag: nothing to cover.
  lags_.push_back(std::max(0.0, stamp_s - it->clock_s));
  if (lags_.size() > kLagWindow) lags_.pop_front();
  if (stamp_s > it->activation_s + kStampToleranceS) ++late_arrivals_;
  return true;
}

double DeliveryEstimator::lagMaxS() const {
  return lags_.empty() ? 0.0 : *std::max_element(lags_.begin(), lags_.end());
}

double DeliveryEstimator::deliveryS() const {
  return std::min(cap_s_, std::max(floor_s_, kLagFactor * lagMaxS()));
}

}  // namespace faep::service
