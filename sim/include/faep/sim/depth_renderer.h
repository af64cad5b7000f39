// Simulated depth camera: renders 16UC1 frames (mm, 0 = no return) from the ground truth.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "faep/map/occupancy_map.h"
#include "faep/sensing/camera.h"
#include "faep/sim/scene.h"

namespace faep::sim {

struct DepthRendererConfig {
  sensing::PinholeCamera camera;
  // Beyond this range the camera returns nothing (pixel value 0).
  double max_range_m = 4.5;
  // Rendering threads (1 or 2): the frame is split in two halves of rows. One is enough for the
  // face method (about 1.5 ms per 640 x 480 frame at stride 2 in the office).
  int threads = 1;
  // Method: false = surface faces with a depth buffer (fast, default); true = one voxel
  // traversal per pixel. Both give the first occupied voxel's entry face along each pixel ray.
  bool use_raycast = false;
};

// One ray per pixel through pixel coordinates (u, v) exactly (the ray rayAtUnitDepth(u, v), the
// same convention the map integrator uses to back-project); the pixel holds the depth along optical
// z (range * dir_C.z / |dir_C|) of the first occupied voxel's entry face, rounded to mm. A hit
// farther than max_range_m (measured along the ray) gives 0; a camera inside an obstacle sees 0.
//
// The default method never marches rays: the first occupied voxel a ray from free space enters is
// entered through a "surface face" (an occupied voxel's face whose neighbour is free), so the
// nearest surface face a pixel ray crosses from its free side is that voxel's entry face. The
// renderer merges coplanar surface faces into rectangles once, and per frame intersects each
// rectangle in range that faces the camera with the pixel rays inside its projected bounding box
// (a depth buffer).
class DepthRenderer {
 public:
  DepthRenderer(const GroundTruth& truth, const DepthRendererConfig& config);
  // Renders a frame from camera pose T_W_C. pixel_stride > 1 renders only every n-th pixel in u
  // and v (the others stay 0): the in-process simulator uses it when the integrator skips pixels.
  sensing::DepthImage render(const Pose& T_W_C, int pixel_stride = 1) const;
  const DepthRendererConfig& config() const { return config_; }
  size_t surfaceFaceCount() const { return face_count_; }
  size_t rectangleCount() const { return rects_.size(); }

 private:
  // A rectangle of coplanar surface faces (greedy merge of adjacent faces with the same
  // orientation), axis-aligned: plane `axis` = plane_m, camera-side when the camera coordinate is
  // beyond the plane in the `positive` direction.
  struct Rect {
    uint8_t axis;
    bool positive;
    double plane_m;
    double lo1, hi1, lo2, hi2;  // extent on axes (axis+1)%3 and (axis+2)%3
  };
  sensing::DepthImage renderRaycast(const Pose& T_W_C, int stride) const;
  sensing::DepthImage renderFaces(const Pose& T_W_C, int stride) const;

  const GroundTruth& truth_;
  DepthRendererConfig config_;
  // Per pixel (row-major): unit ray direction in the camera frame.
  std::vector<Vec3> unit_dirs_C_;
  std::vector<Rect> rects_;
  size_t face_count_ = 0;
  // Distinguishes renderers in the per-thread cache of sampled rays (an address could be reused).
  uint64_t id_ = 0;
  struct SampledRays {
    uint64_t renderer_id = 0;
    int stride = 0;
    std::vector<Vec3> dirs_C;  // unit_dirs_C_ of the pixels on the stride lattice, row-major
  };
};

// Renders the next frames on a worker thread while the caller integrates the current one and
// plans: request(poses) lists the frames the caller expects next, in order; take(pose) returns
// the first when its pose is exactly (bitwise) the requested one, and otherwise drops the list
// and renders that pose itself. A frame depends only on its pose, so the frames are the same as
// rendering each one in turn. Rendering several frames ahead lets the worker use the time the
// caller spends planning.
class AheadRenderer {
 public:
  // Work done on each frame right after it is rendered, in the thread that rendered it: the
  // simulator prepares the frame's rays for the map there (OccupancyMap::prepareDepth), so the
  // worker takes that share of the integration too. `next`: the frame is the first the caller
  // will take (false: the caller is further behind, busy with something else). It must not touch
  // what the caller changes.
  using FramePrep =
      std::function<void(const sensing::DepthImage& frame, const Pose& T_W_C, map::PreparedDepth* out, bool next)>;

  // enabled = false: no worker; take() renders (and prepares) in the caller's thread. At most
  // max_ahead frames are rendered ahead.
  AheadRenderer(const DepthRenderer& renderer, int pixel_stride, bool enabled, FramePrep prep = {},
                int max_ahead = 1);
  ~AheadRenderer();
  AheadRenderer(const AheadRenderer&) = delete;
  AheadRenderer& operator=(const AheadRenderer&) = delete;

  // The poses of the frames the caller will take next, in order (the first max_ahead are used).
  // Frames already requested for the same leading poses are kept; the others are dropped.
  void request(const std::vector<Pose>& poses);
  void request(const Pose& T_W_C) { request(std::vector<Pose>{T_W_C}); }
  // *render_ms: how long rendering this frame took (in whichever thread rendered it);
  // *ahead: whether the frame came from the worker. With a FramePrep and `prepared`, *prepared
  // receives the prepared frame (buffers are swapped, not copied) and *prep_ms its time.
  // *waited: whether the caller had to wait for the worker to finish the frame.
  sensing::DepthImage take(const Pose& T_W_C, double* render_ms, bool* ahead,
                           map::PreparedDepth* prepared = nullptr, double* prep_ms = nullptr,
                           bool* waited = nullptr);

 private:
  struct Job {
    Pose pose = Pose::Identity();
    bool running = false, done = false;
    sensing::DepthImage frame;
    map::PreparedDepth prepared;
    double render_ms = 0.0, prep_ms = 0.0;
  };
  void work();
  std::shared_ptr<Job> newJob(const Pose& pose);  // mutex_ held
  void recycle(Job* job);                         // mutex_ held: keeps its buffers for newJob
  void dropFrom(size_t keep);                     // mutex_ held: drops the jobs from index keep on

  const DepthRenderer& renderer_;
  const int stride_;
  const FramePrep prep_;
  const int max_ahead_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::deque<std::shared_ptr<Job>> queue_;  // the requested frames, in the caller's order
  std::vector<map::PreparedDepth> spare_;   // buffers of finished jobs
  std::thread worker_;
};

}  // namespace faep::sim
