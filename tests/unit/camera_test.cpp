// Camera model, depth images, body-to-camera poses and FUEL's FOV model.
#include "faep/sensing/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace faep::sensing {
namespace {

TEST(CameraPose, YawZeroLooksAlongWorldX) {
  const Pose T = cameraPoseFromBody(Vec3(1, 2, 3), 0.0);
  EXPECT_TRUE((T.linear() * Vec3::UnitZ()).isApprox(Vec3::UnitX()));   // optical z = world +x
  EXPECT_TRUE((T.linear() * Vec3::UnitX()).isApprox(-Vec3::UnitY()));  // optical x = right
  EXPECT_TRUE((T.linear() * Vec3::UnitY()).isApprox(-Vec3::UnitZ()));  // optical y = down
  EXPECT_TRUE(T.translation().isApprox(Vec3(1, 2, 3)));
}

TEST(CameraPose, YawNinetyLooksAlongWorldY) {
  const Pose T = cameraPoseFromBody(Vec3::Zero(), M_PI / 2);
  EXPECT_TRUE((T.linear() * Vec3::UnitZ()).isApprox(Vec3::UnitY(), 1e-12));
}

TEST(PinholeCamera, ProjectInvertsRay) {
  PinholeCamera cam;
  const Vec3 p = cam.rayAtUnitDepth(100.5, 50.25) * 2.5;
  double u, v;
  ASSERT_TRUE(cam.project(p, &u, &v));
  EXPECT_NEAR(u, 100.5, 1e-9);
  EXPECT_NEAR(v, 50.25, 1e-9);
  EXPECT_FALSE(cam.project(Vec3(0, 0, -1), &u, &v));
  EXPECT_NEAR(cam.halfFovXRad(), 40.0 * M_PI / 180, 1e-4);
  EXPECT_NEAR(cam.halfFovYRad(), 30.0 * M_PI / 180, 1e-4);
}

TEST(CameraFovModel, InsideHandCases) {
  const FovModel fov;  // 30 deg up/down, 40 deg left/right, 4.5 m
  const Vec3 c(0, 0, 1);
  EXPECT_TRUE(fov.inside(c, 0.0, Vec3(2, 0, 1)));
  EXPECT_FALSE(fov.inside(c, 0.0, Vec3(-2, 0, 1)));   // behind
  EXPECT_FALSE(fov.inside(c, 0.0, Vec3(4.6, 0, 1)));  // beyond max range
  EXPECT_TRUE(fov.inside(c, 0.0, Vec3(4.4, 0, 1)));
  // tan(40 deg) * 2 = 1.678: left / right edges.
  EXPECT_TRUE(fov.inside(c, 0.0, Vec3(2, 1.6, 1)));
  EXPECT_FALSE(fov.inside(c, 0.0, Vec3(2, 1.75, 1)));
  EXPECT_TRUE(fov.inside(c, 0.0, Vec3(2, -1.6, 1)));
  EXPECT_FALSE(fov.inside(c, 0.0, Vec3(2, -1.75, 1)));
  // tan(30 deg) * 2 = 1.155: top / bottom.
  EXPECT_TRUE(fov.inside(c, 0.0, Vec3(2, 0, 2.1)));
  EXPECT_FALSE(fov.inside(c, 0.0, Vec3(2, 0, 2.2)));
  EXPECT_FALSE(fov.inside(c, 0.0, Vec3(2, 0, -0.2)));
  // Yaw 90 deg: looking along +y.
  EXPECT_TRUE(fov.inside(c, M_PI / 2, Vec3(0, 2, 1)));
  EXPECT_FALSE(fov.inside(c, M_PI / 2, Vec3(2, 0, 1)));
}

TEST(CameraFovModel, FromDefaultCamera) {
  const FovModel fov = FovModel::FromCamera(PinholeCamera(), 4.5);
  EXPECT_NEAR(fov.left_half_angle_rad, 40.0 * M_PI / 180, 1e-4);
  EXPECT_NEAR(fov.right_half_angle_rad, 40.0 * M_PI / 180, 1e-4);
  EXPECT_NEAR(fov.top_half_angle_rad, 30.0 * M_PI / 180, 1e-4);
  EXPECT_DOUBLE_EQ(fov.max_range_m, 4.5);
}

TEST(CameraDepthImage, SizeMismatchMessage) {
  DepthImage img = DepthImage::Make(4, 3, DepthEncoding::k16UC1);
  std::string why;
  EXPECT_TRUE(img.IsValid(&why));
  img.data.resize(10);
  EXPECT_FALSE(img.IsValid(&why));
  EXPECT_NE(why.find("10 bytes"), std::string::npos) << why;
  EXPECT_NE(why.find("expected 24"), std::string::npos) << why;
  DepthImage empty;
  EXPECT_FALSE(empty.IsValid(&why));
  EXPECT_NE(why.find("0x0"), std::string::npos) << why;
}

TEST(CameraDepthImage, EncodingsAndNoReturn) {
  DepthImage mm = DepthImage::Make(2, 1, DepthEncoding::k16UC1);
  mm.setDepthM(0, 0, 3.0f);
  EXPECT_NEAR(mm.depthM(0, 0), 3.0f, 1e-6);
  EXPECT_EQ(mm.depthM(1, 0), 0.0f);
  DepthImage m = DepthImage::Make(2, 1, DepthEncoding::k32FC1);
  m.setDepthM(0, 0, std::numeric_limits<float>::quiet_NaN());
  m.setDepthM(1, 0, 2.25f);
  EXPECT_EQ(m.depthM(0, 0), 0.0f);
  EXPECT_EQ(m.depthM(1, 0), 2.25f);
}

}  // namespace
}  // namespace faep::sensing
