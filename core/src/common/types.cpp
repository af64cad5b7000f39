// Angle helpers.
#include "faep/common/types.h"

#include <cmath>

namespace faep {

double wrapAngle(double angle_rad) {
  double a = std::fmod(angle_rad + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

double angleDistance(double a_rad, double b_rad) {
  const double d = std::fabs(wrapAngle(a_rad - b_rad));
  return std::min(d, 2.0 * M_PI - d);
}

}  // namespace faep
