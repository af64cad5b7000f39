// Simulated depth camera: renders 16UC1 frames (mm, 0 = no return) from the ground truth.
#pragma once

#include <vector>

#include "faep/sensing/camera.h"
#include "faep/sim/scene.h"

namespace faep::sim {

struct DepthRendererConfig {
  sensing::PinholeCamera camera;
  // Beyond this range the camera returns nothing (pixel value 0).
  double max_range_m = 4.5;
  // Rendering threads (1 or 2): the frame is split in two halves of rows.
  int threads = 2;
};

// One ray per pixel through pixel coordinates (u, v) exactly (the ray rayAtUnitDepth(u, v), the
// same convention the map integrator uses to back-project), cast through the ground truth; the
// pixel holds the hit's depth along optical z (range * dir_C.z / |dir_C|) rounded to mm. A hit
// farther than max_range_m (measured along the ray) gives 0.
class DepthRenderer {
 public:
  DepthRenderer(const GroundTruth& truth, const DepthRendererConfig& config);
  // Renders a frame from camera pose T_W_C. pixel_stride > 1 renders only every n-th pixel in u
  // and v (the others stay 0): the in-process simulator uses it when the integrator skips pixels.
  sensing::DepthImage render(const Pose& T_W_C, int pixel_stride = 1) const;
  const DepthRendererConfig& config() const { return config_; }

 private:
  const GroundTruth& truth_;
  DepthRendererConfig config_;
  // Per pixel (row-major): unit ray direction in the camera frame and its optical-z component.
  std::vector<Vec3> unit_dirs_C_;
};

}  // namespace faep::sim
