// FrameAssembler (the bridge's and `faep replay --bag`'s input checks and stamp synchronisation):
// hand-checked interpolation, order independence, and each rejection naming its field.
#include "faep/ros/frame_assembler.h"

#include <gtest/gtest.h>

#include <boost/make_shared.hpp>

#include <cmath>

namespace faep::rosbridge {
namespace {

sensor_msgs::CameraInfo info(int w = 4, int h = 2) {
  sensor_msgs::CameraInfo m;
  m.width = w;
  m.height = h;
  m.K = {2, 0, 2, 0, 2, 1, 0, 0, 1};
  return m;
}

nav_msgs::Odometry odom(double t, double x, double yaw = 0.0) {
  nav_msgs::Odometry m;
  m.header.stamp = ::ros::Time(t);
  m.child_frame_id = "body";
  m.pose.pose.position.x = x;
  m.pose.pose.orientation.w = std::cos(yaw / 2);
  m.pose.pose.orientation.z = std::sin(yaw / 2);
  m.twist.twist.linear.x = x;  // velocity = x, so interpolation is checkable too
  return m;
}

sensor_msgs::ImageConstPtr image(double t, const std::string& enc = "16UC1", int w = 4, int h = 2) {
  auto m = boost::make_shared<sensor_msgs::Image>();
  m->header.stamp = ::ros::Time(t);
  m->width = w;
  m->height = h;
  m->encoding = enc;
  m->step = w * 2 + 2;  // one padding pixel per row: packing removes it
  m->data.assign(m->step * h, 7);
  return m;
}

FrameAssembler ready() {
  FrameAssembler a;
  a.setBodyToCamera(Eigen::Isometry3d::Identity());
  InputIssue is;
  EXPECT_TRUE(a.addCameraInfo(info(), &is));
  return a;
}

TEST(FrameAssembler, InterpolatesOdometryToTheFrameStamp) {
  FrameAssembler a = ready();
  InputIssue is;
  ASSERT_TRUE(a.addOdometry(odom(1.0, 0.0, 0.0), &is));
  ASSERT_TRUE(a.addImage(image(1.25), 0.0, &is));
  EXPECT_TRUE(a.takeReady().empty());  // no odometry at or after 1.25 yet
  ASSERT_TRUE(a.addOdometry(odom(2.0, 4.0, M_PI / 2), &is));
  const auto frames = a.takeReady();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_DOUBLE_EQ(frames[0].stamp, 1.25);
  EXPECT_NEAR(frames[0].odom.p_W.x(), 1.0, 1e-12);  // a quarter of the way from 0 to 4
  EXPECT_NEAR(frames[0].odom.v_W.x(), 1.0, 1e-12);
  EXPECT_NEAR(frames[0].odom.yaw_rad, M_PI / 8, 1e-9);  // slerp a quarter of 90 deg
  EXPECT_EQ(frames[0].size(), 4u * 2 * 2);              // padding removed
  EXPECT_EQ(frames[0].image, nullptr);                   // ... into a copy
  EXPECT_NEAR(frames[0].T_W_C.translation().x(), 1.0, 1e-12);
}

// rosbag play of a bag recorded under sim time can deliver several odometry messages before the
// (larger) image of the first stamp: the odometry at the image's stamp must still be there.
TEST(FrameAssembler, OdometryAheadOfTheFirstImageIsKeptForIt) {
  FrameAssembler a = ready();
  InputIssue is;
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(a.addOdometry(odom(k * 0.1, k * 1.0), &is));
  ASSERT_TRUE(a.addImage(image(0.0), 0.0, &is));
  ASSERT_TRUE(a.addImage(image(0.15), 0.0, &is));
  const auto frames = a.takeReady();
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_NEAR(frames[0].odom.p_W.x(), 0.0, 1e-12);
  EXPECT_NEAR(frames[1].odom.p_W.x(), 1.5, 1e-9);
  EXPECT_EQ(a.counters().count("frames_before_first_odometry"), 0u);
}

TEST(FrameAssembler, OdometryWithoutImagesStaysBounded) {
  AssemblerOptions o;
  o.max_odometry_samples = 10;
  FrameAssembler a(o);
  a.setBodyToCamera(Eigen::Isometry3d::Identity());
  InputIssue is;
  ASSERT_TRUE(a.addCameraInfo(info(), &is));
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(a.addOdometry(odom(k * 0.01, k * 0.01), &is));
  ASSERT_TRUE(a.addImage(image(0.95), 0.0, &is));
  const auto frames = a.takeReady();
  ASSERT_EQ(frames.size(), 1u);  // the newest samples were kept
  EXPECT_NEAR(frames[0].odom.p_W.x(), 0.95, 1e-9);
  EXPECT_EQ(a.counters().at("odometry_dropped_unused"), 90);
}

TEST(FrameAssembler, PackedRowsAreSentFromTheMessageWithoutACopy) {
  FrameAssembler a = ready();
  InputIssue is;
  auto img = boost::make_shared<sensor_msgs::Image>(*image(1.0));
  img->step = 4 * 2;  // no padding
  img->data.assign(img->step * img->height, 9);
  ASSERT_TRUE(a.addOdometry(odom(1.0, 0.0, 0.0), &is));
  ASSERT_TRUE(a.addImage(img, 0.0, &is));
  const auto frames = a.takeReady();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].size(), 4u * 2 * 2);
  EXPECT_EQ(frames[0].data(), reinterpret_cast<const char*>(img->data.data()));
  EXPECT_TRUE(frames[0].bytes.empty());
}

TEST(FrameAssembler, ImageBeforeCameraInfoWaitsForIt) {
  FrameAssembler a;
  a.setBodyToCamera(Eigen::Isometry3d::Identity());
  InputIssue is;
  ASSERT_TRUE(a.addImage(image(1.0), 0.0, &is));
  ASSERT_TRUE(a.addOdometry(odom(1.0, 3.0), &is));
  EXPECT_TRUE(a.takeReady().empty());
  ASSERT_TRUE(a.addCameraInfo(info(), &is));
  const auto frames = a.takeReady();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_DOUBLE_EQ(frames[0].odom.p_W.x(), 3.0);  // same stamp: that odometry exactly
}

TEST(FrameAssembler, RejectionsNameTheField) {
  FrameAssembler a = ready();
  InputIssue is;
  EXPECT_FALSE(a.addImage(image(1.0, "rgb8"), 0.0, &is));
  EXPECT_EQ(is.field, "encoding");
  EXPECT_FALSE(a.addImage(image(1.0, "16UC1", 8, 2), 0.0, &is));
  EXPECT_EQ(is.field, "width");
  EXPECT_FALSE(a.addCameraInfo(info(8, 2), &is));
  EXPECT_EQ(is.field, "width");
  auto k = info();
  k.K[0] = 3;
  EXPECT_FALSE(a.addCameraInfo(k, &is));
  EXPECT_EQ(is.field, "K (fx)");
  auto nan = odom(1.0, 0.0);
  nan.pose.pose.position.y = std::nan("");
  EXPECT_FALSE(a.addOdometry(nan, &is));
  EXPECT_EQ(is.field, "pose.pose.position");
  ASSERT_TRUE(a.addImage(image(2.0), 0.0, &is));
  EXPECT_FALSE(a.addImage(image(1.5), 0.0, &is));
  EXPECT_EQ(is.field, "header.stamp");
  ASSERT_TRUE(a.addOdometry(odom(3.0, 0.0), &is));
  EXPECT_FALSE(a.addOdometry(odom(2.5, 0.0), &is));
  EXPECT_EQ(is.field, "header.stamp");
}

TEST(FrameAssembler, FlushSendsWaitingFramesWithTheNewestOdometryAndCountsThem) {
  FrameAssembler a = ready();
  InputIssue is;
  ASSERT_TRUE(a.addOdometry(odom(1.0, 2.0), &is));
  ASSERT_TRUE(a.addImage(image(1.5), 0.0, &is));
  const auto frames = a.flush();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_DOUBLE_EQ(frames[0].odom.p_W.x(), 2.0);
  EXPECT_EQ(a.counters().at("frames_with_held_odometry"), 1);
}

}  // namespace
}  // namespace faep::rosbridge
