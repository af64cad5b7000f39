// The two questions trajectory planning asks of the world: is a point free, and how far is it from
// the nearest obstacle. Planners depend on this interface, not on the occupancy map, so they can be
// tested against analytic worlds; MapEnv adapts map::OccupancyMap.
#pragma once

#include "faep/common/types.h"

namespace faep::map {
class OccupancyMap;
}

namespace faep::motion {

class CollisionEnv {
 public:
  virtual ~CollisionEnv() = default;
  // Whether the vehicle centre may be at p_W (known free, outside the obstacle inflation, in bounds).
  virtual bool isFree(const Vec3& p_W) const = 0;
  // Distance (m) from p_W to the nearest obstacle; if grad_W is given it receives d(distance)/dp.
  virtual double distance(const Vec3& p_W, Vec3* grad_W) const = 0;
};

// CollisionEnv over an occupancy map: isFree = in map, known free and not inflated-occupied;
// distance = the map's ESDF (the caller keeps the ESDF up to date). Lives in its own translation
// unit (map_env.cpp) so that code which never names it does not pull in the map at link time.
class MapEnv final : public CollisionEnv {
 public:
  explicit MapEnv(const map::OccupancyMap& map) : map_(map) {}
  bool isFree(const Vec3& p_W) const override;
  double distance(const Vec3& p_W, Vec3* grad_W) const override;

 private:
  const map::OccupancyMap& map_;
};

}  // namespace faep::motion
