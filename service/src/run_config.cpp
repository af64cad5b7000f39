// Range checks of the run configuration and the compute-time mode's name; see run_config.h.
#include "faep/service/run_config.h"

#include <sstream>

namespace faep::service {

bool SimConfig::IsValid(std::string* why) const {
  if (!camera.IsValid(why)) {
    if (why) *why = "sim." + *why;
    return false;
  }
  std::ostringstream os;
  if (!(camera_rate_hz >= 1 && camera_rate_hz <= 200)) os << "sim.camera_rate_hz = " << camera_rate_hz << " must be in [1, 200]";
  else if (!(vehicle_radius_m >= 0 && vehicle_radius_m <= 2)) os << "sim.vehicle_radius_m = " << vehicle_radius_m << " must be in [0, 2]";
  else if (!(tracking_lag_s >= 0 && tracking_lag_s <= 2)) os << "sim.tracking_lag_s = " << tracking_lag_s << " must be in [0, 2]";
  else if (!(stuck_timeout_s > 0)) os << "sim.stuck_timeout_s = " << stuck_timeout_s << " must be > 0";
  else if (!(retry_interval_s >= 0)) os << "sim.retry_interval_s = " << retry_interval_s << " must be >= 0";
  else if (!(live_delivery_s >= 0 && live_delivery_s <= 5)) os << "sim.live_delivery_s = " << live_delivery_s << " must be in [0, 5]";
  else if (!(progress_interval_s > 0)) os << "sim.progress_interval_s = " << progress_interval_s << " must be > 0";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

bool RunConfig::IsValid(std::string* why) const {
  return map.IsValid(why) && sensing.IsValid(why) && planner.IsValid(why) && sim.IsValid(why);
}

const char* toString(ComputeTimeMode m) {
  switch (m) {
    case ComputeTimeMode::kMeasured: return "measured";
    case ComputeTimeMode::kZero: return "zero";
    case ComputeTimeMode::kFixed: return "fixed";
  }
  return "unknown";
}

}  // namespace faep::service
