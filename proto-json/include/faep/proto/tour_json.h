// The `tour` object of a trajectory notification (PROTOCOL.md, "The planner's tour in trajectory
// notifications"): the global tour and the refined local path of the plan that made the trajectory.
#pragma once

#include <nlohmann/json.hpp>

#include "faep/planner/planner.h"

namespace faep::proto {

// {"plan_id", "global": [[x, y, z], ...], "refined": [[x, y, z, yaw], ...], "target_uid"}.
nlohmann::json tourToJson(const planner::PlanView& view);

}  // namespace faep::proto
