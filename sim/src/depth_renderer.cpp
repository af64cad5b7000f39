// DepthRenderer: one ray per pixel through the ground truth, depth along optical z in mm.
#include "faep/sim/depth_renderer.h"

#include <cmath>
#include <cstring>
#include <thread>

namespace faep::sim {

DepthRenderer::DepthRenderer(const GroundTruth& truth, const DepthRendererConfig& config)
    : truth_(truth), config_(config) {
  const auto& cam = config_.camera;
  unit_dirs_C_.resize(static_cast<size_t>(cam.width_px) * cam.height_px);
  for (int v = 0; v < cam.height_px; ++v)
    for (int u = 0; u < cam.width_px; ++u)
      unit_dirs_C_[static_cast<size_t>(v) * cam.width_px + u] = cam.rayAtUnitDepth(u, v).normalized();
}

sensing::DepthImage DepthRenderer::render(const Pose& T_W_C, int pixel_stride) const {
  const auto& cam = config_.camera;
  auto img = sensing::DepthImage::Make(cam.width_px, cam.height_px, sensing::DepthEncoding::k16UC1);
  const int stride = std::max(1, pixel_stride);
  const Eigen::Matrix3d R_W_C = T_W_C.linear();
  const Vec3 origin_W = T_W_C.translation();
  uint8_t* out = img.data.data();
  auto renderRows = [&](int v_begin, int v_end) {
    for (int v = v_begin; v < v_end; v += stride)
      for (int u = 0; u < cam.width_px; u += stride) {
        const size_t i = static_cast<size_t>(v) * cam.width_px + u;
        const Vec3& d_C = unit_dirs_C_[i];
        const double range = truth_.raycast(origin_W, R_W_C * d_C, config_.max_range_m);
        if (range <= 0.0) continue;  // no return, or the camera sits inside an obstacle
        const double mm = std::round(range * d_C.z() * 1000.0);
        const uint16_t px = static_cast<uint16_t>(std::min(mm, 65535.0));
        std::memcpy(out + 2 * i, &px, 2);
      }
  };
  // Two halves of the rows in parallel (pixels are independent; the result does not depend on
  // the split). The split row is a multiple of the stride so both halves sample the same grid.
  const int threads = config_.threads > 0 ? config_.threads : 1;
  if (threads <= 1) {
    renderRows(0, cam.height_px);
  } else {
    const int mid = (cam.height_px / 2 / stride) * stride;
    std::thread worker(renderRows, mid, cam.height_px);
    renderRows(0, mid);
    worker.join();
  }
  return img;
}

}  // namespace faep::sim
