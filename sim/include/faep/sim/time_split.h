// Where a run's time goes: each flown interval classed as flying towards new space, flying
// through explored space (revisits, backtracking), turning in place, or stopped.
#pragma once

#include <vector>

#include "faep/sim/explorer.h"

namespace faep::sim {

struct TimeSplitConfig {
  // Below this speed the vehicle is not flying (m/s); below this yaw rate it is not turning (rad/s).
  double min_speed_mps = 0.1;
  double min_yaw_rate_radps = 0.1;
  // A flying interval is "towards new space" when the explored volume grows at least this fast
  // over the progress interval holding it (m^3/s); slower growth is flight through explored space.
  double new_space_rate_m3ps = 1.0;
};

struct TimeSplit {
  double new_space_s = 0.0;
  double explored_space_s = 0.0;
  double turning_s = 0.0;
  double stopped_s = 0.0;
  double totalS() const { return new_space_s + explored_space_s + turning_s + stopped_s; }
};

// Splits the time between consecutive flown samples (report.flown) by the state at the interval's
// start: speed < min_speed and |yaw rate| < min_yaw_rate: stopped; speed < min_speed: turning in
// place; else flying, towards new space or through explored space by the growth of the explored
// volume between the progress samples (report.progress) around it. The parts sum to the flown time.
TimeSplit splitTime(const RunReport& report, const TimeSplitConfig& config = {});

}  // namespace faep::sim
