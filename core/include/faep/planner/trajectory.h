// Trajectories handed from planners to vehicles: position and yaw over absolute time.
#pragma once

#include <memory>
#include <vector>

#include "faep/common/types.h"

namespace faep::planner {

struct TrajectoryPoint {
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Vec3 a_W = Vec3::Zero();
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;
};

// A trajectory over [startTimeS(), startTimeS() + durationS()] in absolute time; sampling outside
// clamps to the ends (holding the final position with zero velocity).
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual double startTimeS() const = 0;
  virtual double durationS() const = 0;
  virtual TrajectoryPoint sample(double t_s) const = 0;
  // The same trajectory starting at new_start_s (a plan from hover may start whenever it arrives).
  virtual std::shared_ptr<const Trajectory> shifted(double new_start_s) const = 0;
  double endTimeS() const { return startTimeS() + durationS(); }
  // Whether it starts at rest: zero velocity, acceleration and yaw rate (within tol).
  bool startsAtRest(double tol = 1e-6) const;
};

// A cubic c0 + c1 t + c2 t^2 + c3 t^3 re-expanded around t = s (its Taylor coefficients at s).
Eigen::Vector4d shiftCubic(const Eigen::Vector4d& c, double s);

// Piecewise-polynomial trajectory: consecutive segments, each a cubic in position per axis and a
// cubic in yaw (unwrapped), over its own duration.
class PiecewiseTrajectory final : public Trajectory {
 public:
  struct Segment {
    double duration_s = 0.0;
    // p(t) = c0 + c1 t + c2 t^2 + c3 t^3, t in [0, duration_s]
    Eigen::Matrix<double, 3, 4> pos_coeffs = Eigen::Matrix<double, 3, 4>::Zero();
    Eigen::Vector4d yaw_coeffs = Eigen::Vector4d::Zero();
  };

  explicit PiecewiseTrajectory(double start_time_s) : start_time_s_(start_time_s) {}
  void addSegment(const Segment& segment);
  // A segment at rest at p_W turning yaw from yaw0 to yaw1 (unwrapped) with a cubic profile.
  void addTurn(const Vec3& p_W, double yaw0_rad, double yaw1_rad, double duration_s);
  // A straight rest-to-rest segment with a cubic position profile, holding yaw.
  void addStraight(const Vec3& a_W, const Vec3& b_W, double yaw_rad, double duration_s);
  // A straight segment from rest to rest with zero acceleration at both ends (so that it joins
  // a hover without an acceleration step), as three cubic segments of T/4, T/2, T/4: the
  // acceleration ramps 0 -> A -> -A -> 0 with A = 8 d / T^2, peak speed 2 d / T (d = |b - a|). The
  // yaw turns from yaw0 by dyaw on a rest-to-rest cubic over T.
  void addSmoothStraight(const Vec3& a_W, const Vec3& b_W, double yaw0_rad, double dyaw_rad, double duration_s);

  double startTimeS() const override { return start_time_s_; }
  double durationS() const override { return total_s_; }
  TrajectoryPoint sample(double t_s) const override;
  std::shared_ptr<const Trajectory> shifted(double new_start_s) const override;
  const std::vector<Segment>& segments() const { return segments_; }

 private:
  double start_time_s_;
  double total_s_ = 0.0;
  std::vector<Segment> segments_;
};

}  // namespace faep::planner
