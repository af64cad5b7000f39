// Pinhole depth camera model, depth frames and the FOV model used for coverage.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "faep/common/types.h"

namespace faep::sensing {

// Pinhole intrinsics. The optical frame is z-forward, x-right, y-down.
struct PinholeCamera {
  int width_px = 640;
  int height_px = 480;
  // Defaults: 80 deg x 60 deg FOV, fx = 320 / tan(40 deg), fy = 240 / tan(30 deg).
  double fx_px = 381.3612;
  double fy_px = 415.6922;
  double cx_px = 320.0;
  double cy_px = 240.0;

  bool IsValid(std::string* why) const;
  // Unit-less ray direction in the camera frame for pixel (u, v) at depth 1 (z = 1).
  Vec3 rayAtUnitDepth(double u_px, double v_px) const {
    return Vec3((u_px - cx_px) / fx_px, (v_px - cy_px) / fy_px, 1.0);
  }
  // Projects a point in the camera frame; false when behind the camera or outside the image.
  bool project(const Vec3& p_C, double* u_px, double* v_px) const;
  // Horizontal / vertical half-angles of the FOV (rad).
  double halfFovXRad() const;
  double halfFovYRad() const;
  // The camera of a frame that keeps every skip-th column and row from (0, 0): pixel (i, j) is
  // pixel (i * skip, j * skip) here; ceil(width / skip) x ceil(height / skip), f / skip, c / skip.
  PinholeCamera decimatedBy(int skip) const;
};

enum class DepthEncoding { k16UC1, k32FC1 };  // 16UC1: mm, 0 = no return. 32FC1: m, 0/NaN = no return.

// A depth frame as delivered by a camera: row-major, tightly packed.
struct DepthImage {
  int width_px = 0;
  int height_px = 0;
  DepthEncoding encoding = DepthEncoding::k16UC1;
  std::vector<uint8_t> data;  // width*height*2 (16UC1) or *4 (32FC1) bytes, little endian

  size_t bytesPerPixel() const { return encoding == DepthEncoding::k16UC1 ? 2 : 4; }
  bool IsValid(std::string* why) const;
  // Depth in metres at (u, v); 0 when the pixel has no return (0, NaN).
  float depthM(int u, int v) const;
  void setDepthM(int u, int v, float depth_m);
  static DepthImage Make(int width_px, int height_px, DepthEncoding encoding);
};

// Camera mounting: optical frame relative to the body frame (body x forward, z up).
// The default maps optical z to body x, optical x to body -y, optical y to body -z.
Pose defaultBodyToCamera();
// Camera pose in world for a body at position p_W with yaw (pitch and roll zero).
Pose cameraPoseFromBody(const Vec3& p_W, double yaw_rad, const Pose& T_B_C = defaultBodyToCamera());

// FOV model used by viewpoint coverage (FUEL's: four plane normals plus a max range),
// camera pitch and roll zero, looking along yaw.
struct FovModel {
  double top_half_angle_rad = 0.5236;    // 30 deg
  double left_half_angle_rad = 0.6981;   // 40 deg
  double right_half_angle_rad = 0.6981;  // 40 deg
  double max_range_m = 4.5;

  static FovModel FromCamera(const PinholeCamera& camera, double max_range_m);
  // Whether p_W is inside the view frustum from position c_W looking along yaw.
  bool inside(const Vec3& c_W, double yaw_rad, const Vec3& p_W) const;
};

}  // namespace faep::sensing
