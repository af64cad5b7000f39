// Simulated depth camera: renders 16UC1 frames (mm, 0 = no return) from the ground truth.
#pragma once

#include "faep/sensing/camera.h"
#include "faep/sim/scene.h"

namespace faep::sim {

struct DepthRendererConfig {
  sensing::PinholeCamera camera;
  // Beyond this range the camera returns nothing (pixel value 0).
  double max_range_m = 4.5;
};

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
};

}  // namespace faep::sim
