// The trajectory notification's `tour` object (tour_json.h).
#include "faep/proto/tour_json.h"

namespace faep::proto {

nlohmann::json tourToJson(const planner::PlanView& view) {
  nlohmann::json global = nlohmann::json::array(), refined = nlohmann::json::array();
  for (const Vec3& p : view.tour_W) global.push_back({p.x(), p.y(), p.z()});
  for (const frontier::Viewpoint& v : view.refined) refined.push_back({v.p_W.x(), v.p_W.y(), v.p_W.z(), v.yaw_rad});
  return {{"plan_id", view.plan_id}, {"global", global}, {"refined", refined}, {"target_uid", view.target_uid}};
}

}  // namespace faep::proto
