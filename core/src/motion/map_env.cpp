// CollisionEnv adapter over the occupancy map.
#include "faep/map/occupancy_map.h"
#include "faep/motion/environment.h"

namespace faep::motion {

bool MapEnv::isFree(const Vec3& p_W) const {
  const Vec3i idx = map_.worldToIndex(p_W);
  return map_.isInMap(idx) && map_.occupancy(idx) == map::Occupancy::kFree && !map_.isInflatedOccupied(idx);
}

double MapEnv::distance(const Vec3& p_W, Vec3* grad_W) const {
  if (grad_W) return map_.distance(p_W, grad_W);
  return map_.distance(p_W);
}

}  // namespace faep::motion
