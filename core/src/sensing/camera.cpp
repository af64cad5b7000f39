// Pinhole camera, depth image access and FUEL's FOV model.
#include "faep/sensing/camera.h"

#include <cmath>
#include <cstring>
#include <sstream>

namespace faep::sensing {

bool PinholeCamera::IsValid(std::string* why) const {
  std::ostringstream os;
  if (width_px <= 0 || width_px > 8192) os << "camera.width_px = " << width_px << " must be in [1, 8192]";
  else if (height_px <= 0 || height_px > 8192) os << "camera.height_px = " << height_px << " must be in [1, 8192]";
  // Focal lengths in [1, 1e6] px: below, a pixel's ray direction overflows; above, no real lens.
  else if (!(fx_px >= 1 && fx_px <= 1e6)) os << "camera.fx_px = " << fx_px << " must be in [1, 1e6]";
  else if (!(fy_px >= 1 && fy_px <= 1e6)) os << "camera.fy_px = " << fy_px << " must be in [1, 1e6]";
  else if (!std::isfinite(cx_px) || cx_px < 0 || cx_px > width_px) os << "camera.cx_px = " << cx_px << " must be in [0, width_px]";
  else if (!std::isfinite(cy_px) || cy_px < 0 || cy_px > height_px) os << "camera.cy_px = " << cy_px << " must be in [0, height_px]";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

bool PinholeCamera::project(const Vec3& p_C, double* u_px, double* v_px) const {
  if (p_C.z() <= 1e-9) return false;
  const double u = fx_px * p_C.x() / p_C.z() + cx_px;
  const double v = fy_px * p_C.y() / p_C.z() + cy_px;
  if (!(u >= 0 && v >= 0 && u < width_px && v < height_px)) return false;  // NaN fails too
  *u_px = u;
  *v_px = v;
  return true;
}

double PinholeCamera::halfFovXRad() const { return std::atan(std::max(cx_px, width_px - cx_px) / fx_px); }
double PinholeCamera::halfFovYRad() const { return std::atan(std::max(cy_px, height_px - cy_px) / fy_px); }

PinholeCamera PinholeCamera::decimatedBy(int skip) const {
  if (skip <= 1) return *this;
  PinholeCamera d = *this;
  d.width_px = (width_px + skip - 1) / skip;
  d.height_px = (height_px + skip - 1) / skip;
  d.fx_px = fx_px / skip;
  d.fy_px = fy_px / skip;
  d.cx_px = cx_px / skip;
  d.cy_px = cy_px / skip;
  return d;
}

bool DepthImage::IsValid(std::string* why) const {
  std::ostringstream os;
  if (width_px <= 0 || height_px <= 0) {
    os << "depth image size " << width_px << "x" << height_px << " must be positive";
  } else {
    const size_t expected = static_cast<size_t>(width_px) * height_px * bytesPerPixel();
    if (data.size() != expected)
      os << "depth data has " << data.size() << " bytes, expected " << expected << " (" << width_px << "x"
         << height_px << "x" << bytesPerPixel() << ")";
  }
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

float DepthImage::depthM(int u, int v) const {
  const size_t i = static_cast<size_t>(v) * width_px + u;
  if (encoding == DepthEncoding::k16UC1) {
    uint16_t mm;
    std::memcpy(&mm, data.data() + 2 * i, 2);
    return mm * 0.001f;
  }
  float m;
  std::memcpy(&m, data.data() + 4 * i, 4);
  return std::isfinite(m) && m > 0 ? m : 0.0f;
}

void DepthImage::setDepthM(int u, int v, float depth_m) {
  const size_t i = static_cast<size_t>(v) * width_px + u;
  if (encoding == DepthEncoding::k16UC1) {
    const float mm_f = std::isfinite(depth_m) && depth_m > 0 ? std::round(depth_m * 1000.0f) : 0.0f;
    const uint16_t mm = static_cast<uint16_t>(std::min(mm_f, 65535.0f));
    std::memcpy(data.data() + 2 * i, &mm, 2);
  } else {
    std::memcpy(data.data() + 4 * i, &depth_m, 4);
  }
}

DepthImage DepthImage::Make(int width_px, int height_px, DepthEncoding encoding) {
  DepthImage img;
  img.width_px = width_px;
  img.height_px = height_px;
  img.encoding = encoding;
  img.data.assign(static_cast<size_t>(width_px) * height_px * img.bytesPerPixel(), 0);
  return img;
}

Pose defaultBodyToCamera() {
  Eigen::Matrix3d R_B_C;
  // Columns: optical x, y, z expressed in the body frame.
  R_B_C << 0, 0, 1,   //
      -1, 0, 0,       //
      0, -1, 0;
  Pose T = Pose::Identity();
  T.linear() = R_B_C;
  return T;
}

Pose cameraPoseFromBody(const Vec3& p_W, double yaw_rad, const Pose& T_B_C) {
  Pose T_W_B = Pose::Identity();
  T_W_B.linear() = Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()).toRotationMatrix();
  T_W_B.translation() = p_W;
  return T_W_B * T_B_C;
}

FovModel FovModel::FromCamera(const PinholeCamera& camera, double max_range_m) {
  FovModel fov;
  // Vertical: the smaller of the two half-angles, so the model never claims unseen cells.
  fov.top_half_angle_rad = std::atan(std::min(camera.cy_px, camera.height_px - camera.cy_px) / camera.fy_px);
  fov.left_half_angle_rad = std::atan(camera.cx_px / camera.fx_px);
  fov.right_half_angle_rad = std::atan((camera.width_px - camera.cx_px) / camera.fx_px);
  fov.max_range_m = max_range_m;
  return fov;
}

bool FovModel::inside(const Vec3& c_W, double yaw_rad, const Vec3& p_W) const {
  const Vec3 d = p_W - c_W;
  if (!(d.norm() <= max_range_m)) return false;  // NaN fails too
  // Into the body frame (yaw only): x forward, y left, z up.
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const double x = c * d.x() + s * d.y();
  const double y = -s * d.x() + c * d.y();
  const double z = d.z();
  // Written as "inside" tests, so that a NaN anywhere (yaw, point) is outside.
  if (!(x > 0)) return false;
  if (!(std::fabs(z) <= x * std::tan(top_half_angle_rad))) return false;
  if (!(y <= x * std::tan(left_half_angle_rad))) return false;
  if (!(-y <= x * std::tan(right_half_angle_rad))) return false;
  return true;
}

}  // namespace faep::sensing
