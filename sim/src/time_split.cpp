// Time split of a flown run (new space, explored space, turning in place, stopped).
#include "faep/sim/time_split.h"

#include <algorithm>
#include <cmath>

namespace faep::sim {

TimeSplit splitTime(const RunReport& report, const TimeSplitConfig& config) {
  TimeSplit split;
  const std::vector<FlownSample>& f = report.flown;
  const std::vector<ProgressSample>& prog = report.progress;
  // Volume growth rate over the progress interval holding t (0 when there is none).
  auto growthRate = [&](double t) {
    const auto it = std::upper_bound(prog.begin(), prog.end(), t,
                                     [](double v, const ProgressSample& s) { return v < s.t_s; });
    if (it == prog.begin() || it == prog.end()) return 0.0;
    const ProgressSample& a = *(it - 1);
    const ProgressSample& b = *it;
    return b.t_s > a.t_s ? (b.explored_volume_m3 - a.explored_volume_m3) / (b.t_s - a.t_s) : 0.0;
  };
  for (size_t i = 0; i + 1 < f.size(); ++i) {
    const double dt = f[i + 1].t_s - f[i].t_s;
    if (!(dt > 0)) continue;
    const double speed = f[i].v_W.norm();
    const double yaw_rate = std::fabs(wrapAngle(f[i + 1].yaw_rad - f[i].yaw_rad)) / dt;
    if (speed < config.min_speed_mps) {
      (yaw_rate < config.min_yaw_rate_radps ? split.stopped_s : split.turning_s) += dt;
    } else {
      (growthRate(f[i].t_s) >= config.new_space_rate_m3ps ? split.new_space_s : split.explored_space_s) += dt;
    }
  }
  return split;
}

}  // namespace faep::sim
