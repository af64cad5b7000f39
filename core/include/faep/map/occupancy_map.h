// Log-odds occupancy grid over the exploration box plus a margin, raycast fusion of depth frames and
// point clouds (Amanatides-Woo), obstacle inflation and an exact ESDF. Storage is dense or sparse
// (map.layout, voxel_pages.h); every query and result is the same in both.
//
// Semantics worth knowing (details at each declaration):
// - A voxel is unknown until first observed; its first update starts from log-odds 0 (p = 0.5).
//   With FUEL's numbers one hit gives logit(0.65) = 0.62 (known, free: p < p_occ); three hits in
//   three frames give 1.86 >= logit(0.8) = 1.39: occupied. One miss makes a voxel known and free.
// - One update per voxel and integration call; a hit in that call beats any miss.
// - Inflation is a ball of radius ceil(inflation_m / res) voxels (centre-to-centre), kept as a
//   per-voxel count of occupied voxels within the ball, so queries are O(1).
// - ESDF values are centre-to-centre distances to the nearest obstacle voxel (0 inside obstacles;
//   unsigned), saturated at esdf_max_distance_m. Outside the map the distance is 0 (obstacle); the
//   trilinear interpolation uses 0 for voxel centres outside the map too.
// - Not thread-safe: one writer, no concurrent readers during integrate*/updateEsdf*.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include "faep/common/types.h"
#include "faep/map/voxel_pages.h"
#include "faep/sensing/camera.h"

namespace faep::map {

// How the per-voxel buffers are stored. Dense: one buffer over the whole grid (memory by the box).
// Sparse: pages of kSparsePageVoxels consecutive voxels (linear index order), allocated when a
// voxel in them is first written (memory by the observed space; about 7 % slower integration).
enum class MapLayout { kDense, kSparse };
const char* toString(MapLayout layout);
// "dense" or "sparse"; false for anything else.
bool parseMapLayout(const std::string& name, MapLayout* layout);

struct MapConfig {
  // Storage of the voxel buffers (map.layout: "dense" | "sparse").
  MapLayout layout = MapLayout::kDense;
  // Voxel edge length (m).
  double resolution_m = 0.1;
  // The grid covers the exploration box grown by this margin on every side (m).
  double margin_m = 1.0;
  // Log-odds sensor model (probabilities), FUEL's values. Values are clamped to [p_min, p_max];
  // a voxel is occupied when its probability is >= p_occ; it is unknown until first observed.
  double p_hit = 0.65;
  double p_miss = 0.35;
  double p_min = 0.12;
  double p_max = 0.90;
  double p_occ = 0.80;
  // Obstacles are grown by this radius for planning queries (m).
  double inflation_m = 0.2;
  // ESDF: unknown voxels count as obstacles (FUEL's optimistic = false) unless this is true.
  bool esdf_unknown_as_free = false;
  // The ESDF saturates at this distance (m).
  double esdf_max_distance_m = 2.0;

  bool IsValid(std::string* why) const;
};

struct IntegrationConfig {
  // Depth camera: depth (optical z) below min_range_m is ignored, above max_range_m is "too far".
  // Point clouds: the same with the Euclidean distance from the origin. Free rays for no-return or
  // too-far measurements have Euclidean length max_range_m along the pixel's ray.
  double min_range_m = 0.5;
  double max_range_m = 4.5;
  // Use every n-th pixel in u and v.
  int pixel_skip = 2;
  // A pixel with no return (0 / NaN) or beyond max range clears free space along its ray up to
  // max range. On by default, as in FUEL: a depth camera returns nothing through open doors and
  // across large rooms, and without this those spaces would stay unknown and keep frontiers
  // alive forever. Turn it off for sensors whose dropouts happen in front of real surfaces.
  bool no_return_as_free = true;
  // Cast one ray per end voxel and frame, as FUEL does: a later ray ending in a voxel that already
  // ended a ray this frame only adds its hit there. In a room, a 640x480 frame at skip 2 then casts
  // about 1/17 of its rays (bench/map_bench.cpp). Every hit is still recorded; only the misses of
  // skipped rays off the first ray's path are lost (under 1 % of a frame's observed voxels in
  // tests/unit/occupancy_map_test.cpp). Off: every ray is traced (exact, about 7x slower).
  bool skip_repeated_ray_ends = true;

  bool IsValid(std::string* why) const;
};

enum class Occupancy : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

struct IntegrationResult {
  // AABB of everything this integration touched (sensor origin and ray ends), clamped to the map.
  // Rays are clipped where they leave the map; a clipped end is free, never occupied.
  Box3 updated_box = Box3::Empty();
  // Rays actually traced (see skip_repeated_ray_ends); pixels_* also count point-cloud points.
  int rays_cast = 0;
  int pixels_no_return = 0;
  int pixels_out_of_range = 0;
  // False when the input was rejected (image size does not match the camera, bad config); nothing
  // was integrated and message says why.
  bool ok = true;
  std::string message;
};

// A depth frame turned into the rays a map must trace: the part of integrateDepth that reads no
// voxel. OccupancyMap::prepareDepth reads only the grid geometry, which is fixed at construction,
// so one thread may prepare the next frame while another integrates the current one (the
// simulator's AheadRenderer does, on its worker); integratePrepared then fuses it exactly as
// integrateDepth would have: same marks, same updated box, same counters.
//
// With skip_repeated_ray_ends the frame is deduplicated here: of the rays ending inside the grid,
// only the first (in pixel order) per end voxel is kept; the others only add their hit at that
// voxel (extra_hit_voxels, when the first ray was a free one) and grow the updated box. Whether a
// ray is the first depends on this frame alone (per-frame marks are zero between integrations),
// so the result does not depend on the map. Rays ending outside the grid are always kept: their
// clipped end is found, and deduplicated, by the trace.
//
// Preparation may stop after some rows and go on later, in another thread, with the same image
// (prepareDepth's row_limit, then continueDepth): the simulator splits each frame between its
// render worker and the main thread. The result does not depend on where it stopped.
struct PreparedDepth {
  struct Ray {
    double e[3];  // end point, voxel units (before clipping to the grid)
    bool hit;     // the end is a measured surface (false: a free ray of max range)
  };
  // Rays to trace, in pixel order: the first ray_count entries (the buffer only grows).
  std::vector<Ray> rays;
  size_t ray_count = 0;
  std::vector<uint32_t> extra_hit_voxels;  // end voxels of dropped hit rays whose kept ray is free
  // Bounding box (voxel units) of the dropped rays' ends; empty when lo > hi.
  double dropped_lo[3] = {0, 0, 0}, dropped_hi[3] = {-1, -1, -1};
  double origin[3] = {0, 0, 0};  // sensor origin, voxel units
  // ok / message (input rejected) and the pixels_* counters.
  IntegrationResult counts;
  // The grid the frame was prepared for; integratePrepared rejects another.
  Vec3 grid_min_m = Vec3::Zero();
  Vec3i grid_size = Vec3i::Zero();
  double grid_resolution_m = 0.0;
  // Rows of sampled pixels done so far, of rows_total (pixel rows 0, skip, 2 skip, ...).
  int rows_done = 0, rows_total = 0;
  bool complete() const { return !counts.ok || rows_done >= rows_total; }

  // What continueDepth needs to go on (set by prepareDepth). A pinhole ray is separable:
  // (x/z, y/z, 1) = (column_x[u / skip], row_y[v / skip], 1).
  sensing::PinholeCamera camera;
  Pose T_W_C = Pose::Identity();
  IntegrationConfig config;
  std::vector<double> column_x, row_y;
  // Dedupe state: "ended a kept ray" and "got a hit" bits (words alternate) of the voxels in a
  // cube the rays can reach (clipped to the grid), and the last end voxel (cube index, -1: none).
  std::vector<uint64_t> seen_bits;
  int64_t cube_min[3] = {0, 0, 0}, cube_size[3] = {0, 0, 0};
  int64_t last_end = -1;
  bool last_end_hit = false;
};

class OccupancyMap {
 public:
  OccupancyMap(const MapConfig& config, const Box3& exploration_box);

  const MapConfig& config() const { return config_; }
  const Box3& explorationBox() const { return exploration_box_; }
  // Box covered by the grid (exploration box + margin, snapped to voxels).
  const Box3& mapBox() const { return map_box_; }
  const Vec3i& sizeVoxels() const { return size_; }
  double resolution() const { return config_.resolution_m; }

  // Index <-> world. Index (0,0,0) is the voxel whose min corner is mapBox().min_m.
  Vec3i worldToIndex(const Vec3& p_W) const;
  Vec3 indexToWorld(const Vec3i& idx) const;  // voxel centre
  // (isInMap, occupancy and isInflatedOccupied are inline: searches call them per voxel.)
  bool isInMap(const Vec3i& idx) const {
    return idx.x() >= 0 && idx.y() >= 0 && idx.z() >= 0 && idx.x() < size_.x() && idx.y() < size_.y() &&
           idx.z() < size_.z();
  }
  bool isInMap(const Vec3& p_W) const;
  bool isInBox(const Vec3& p_W) const;  // inside the exploration box
  bool isInBox(const Vec3i& idx) const {  // inline: the frontier scan calls it per voxel
    return (idx.array() >= box_lo_.array()).all() && (idx.array() <= box_hi_.array()).all();
  }
  size_t linearIndex(const Vec3i& idx) const {
    return (static_cast<size_t>(idx.x()) * size_.y() + idx.y()) * size_.z() + idx.z();
  }
  Vec3i fromLinear(size_t linear) const;  // the inverse of linearIndex

  // Fuses one depth frame taken from camera pose T_W_C (prepareDepth, then integratePrepared).
  IntegrationResult integrateDepth(const sensing::DepthImage& depth, const sensing::PinholeCamera& camera,
                                   const Pose& T_W_C, const IntegrationConfig& config);
  // The two halves of integrateDepth (see PreparedDepth). prepareDepth reuses out's buffers and may
  // run on any thread at any time: it reads only the grid geometry. It prepares the first
  // row_limit rows of sampled pixels (all when negative); continueDepth prepares the rest of the
  // same image. On rejected input out->counts.ok is false with a message, and integratePrepared
  // returns that result unchanged; it also refuses an incomplete frame.
  void prepareDepth(const sensing::DepthImage& depth, const sensing::PinholeCamera& camera, const Pose& T_W_C,
                    const IntegrationConfig& config, PreparedDepth* out, int row_limit = -1) const;
  void continueDepth(const sensing::DepthImage& depth, PreparedDepth* out) const;
  IntegrationResult integratePrepared(const PreparedDepth& frame);
  // Fuses a point cloud (points in world, measured from sensor origin). Points beyond max range are
  // truncated to free rays of max range; points closer than min range are ignored.
  IntegrationResult integratePoints(const std::vector<Vec3>& points_W, const Vec3& origin_W,
                                    const IntegrationConfig& config);

  // Queries. Outside the map everything is unknown.
  Occupancy occupancy(const Vec3i& idx) const {
    if (!isInMap(idx)) return Occupancy::kUnknown;
    const int16_t v = log_odds_.get(linearIndex(idx));
    if (v == kUnknownLogOdds) return Occupancy::kUnknown;
    return v >= occ_fx_ ? Occupancy::kOccupied : Occupancy::kFree;
  }
  Occupancy occupancy(const Vec3& p_W) const { return occupancy(worldToIndex(p_W)); }
  bool isKnown(const Vec3i& idx) const { return occupancy(idx) != Occupancy::kUnknown; }
  // Occupied after growing obstacles by inflation_m (a ball, see above). False outside the map.
  // Outside the map nothing is known, hence nothing is (inflated) occupied: callers check isInMap.
  bool isInflatedOccupied(const Vec3i& idx) const { return isInMap(idx) && inflation_count_.get(linearIndex(idx)) > 0; }
  bool isInflatedOccupied(const Vec3& p_W) const { return isInflatedOccupied(worldToIndex(p_W)); }
  // How many occupied voxels' inflation balls cover idx (0 outside the inflation and the map):
  // fewer means farther from the obstacles there (the start-escape rule of motion/astar.h).
  int inflationCount(const Vec3i& idx) const {
    if (!isInMap(idx)) return 0;
    const size_t linear = linearIndex(idx);
    const uint8_t c = inflation_count_.get(linear);
    return c < kInflationOverflow ? c : static_cast<int>(inflation_overflow_.at(linear));
  }
  // By linear index (the caller has checked the voxel is in the map): known free, and known free
  // outside the obstacle inflation (what the searches may fly through).
  bool isFreeLinear(size_t linear) const {
    const int16_t v = log_odds_.get(linear);
    return v != kUnknownLogOdds && v < occ_fx_;
  }
  bool isKnownLinear(size_t linear) const { return log_odds_.get(linear) != kUnknownLogOdds; }
  bool isOccupiedLinear(size_t linear) const {
    const int16_t v = log_odds_.get(linear);
    return v != kUnknownLogOdds && v >= occ_fx_;
  }
  bool isFreeUninflatedLinear(size_t linear) const { return inflation_count_.get(linear) == 0 && isFreeLinear(linear); }
  // Log-odds value of a voxel (for tests and export); NaN when unknown or outside the map.
  float logOdds(const Vec3i& idx) const;
  // Directly sets a voxel (tests, .bt import, snapshots): free = p_min, occupied = p_max.
  // Keeps inflation and the explored volume consistent. Outside the map: ignored.
  void setOccupancy(const Vec3i& idx, Occupancy occ);

  // ESDF: distance (m) from p_W to the nearest obstacle, saturated at esdf_max_distance_m,
  // trilinear interpolation; the gradient is the derivative of that interpolation.
  // updateEsdf recomputes the exact transform for the voxels inside box, reading obstacles up to
  // esdf_max_distance_m around it; voxels outside box keep their previous values. Obstacles are
  // occupied voxels, plus unknown ones unless esdf_unknown_as_free. Before any update every
  // voxel reads 0 (all unknown = obstacle), or the saturation value when unknown counts as free.
  void updateEsdf(const Box3& box);
  void updateEsdfAll();
  double distance(const Vec3& p_W) const;
  double distance(const Vec3& p_W, Vec3* gradient) const;
  double voxelDistance(const Vec3i& idx) const;

  // Known voxels (free or occupied) inside the exploration box x resolution^3.
  double exploredVolumeM3() const;
  // Bytes of the per-voxel buffers divided by the voxel count.
  double bytesPerVoxel() const;
  // Bytes the voxel buffers hold (allocated pages and page tables in the sparse layout).
  size_t mapBytes() const;
  // Known voxels anywhere in the map (the observed space, margin included).
  size_t knownVoxelCount() const { return known_total_; }
  // A voxel set (bit i of the words = linear index i) whose known voxels the map counts as they
  // change, so a caller need not scan it (the simulator's observable voxels for coverage). Replaces
  // the previous set and counts its known voxels now.
  void setCountedVoxels(std::vector<uint64_t> bits);
  size_t knownCountedVoxels() const { return counted_known_; }
  // Class changes (unknown, free, occupied) are counted and stamped by cell of 8^3 voxels:
  // changedSince(box, n) says whether a voxel of a cell meeting the box changed class after
  // classChanges() was n (the frontier finder skips re-sampling where nothing changed).
  uint64_t classChanges() const { return class_changes_; }
  bool changedSince(const Box3& box_W, uint64_t count) const;

  // OctoMap export (.bt, binary: free and occupied leaves at the map resolution). Voxels map one to
  // one onto OctoMap's lattice when mapBox().min_m is a multiple of the resolution; otherwise each
  // voxel goes to the OctoMap voxel holding its centre, and a round trip may shift voxels.
  bool writeBt(const std::string& path, std::string* why) const;
  // The same into a stream (no file: the server answers map.get from memory).
  bool writeBt(std::ostream& out, std::string* why) const;

  // Added: number of voxels in the grid, and the radius (voxels) of the inflation ball.
  size_t voxelCount() const { return voxel_count_; }
  int inflationRadiusVoxels() const { return inflation_radius_vox_; }

 private:
  // Snapshots (map_snapshot.h) read and restore the voxel buffers exactly.
  friend struct MapSnapshotAccess;
  // Implementation state (see occupancy_map.cpp). Budget: at most 8 bytes per voxel in all; this
  // layout uses 6 (2 log-odds + 1 inflation count + 2 ESDF + 1 per-frame mark).
  // Sparse pages: 2^10 consecutive voxels (a few z columns of one x slice).
  static constexpr int kSparsePageBits = 10;
  static constexpr int16_t kUnknownLogOdds = std::numeric_limits<int16_t>::min();
  // Fixed point: log-odds = value / kLogOddsScale.
  static constexpr double kLogOddsScale = 4096.0;
  // Per-frame marks in frame_marks_ (all zero between integrations).
  static constexpr uint8_t kMarkMiss = 1;
  static constexpr uint8_t kMarkHit = 2;
  static constexpr uint8_t kMarkRayEnd = 4;
  enum class Trace { kMissedGrid, kCast, kRepeatedEnd };

  // Prepares rows [frame->rows_done, row_end) of the sampled pixels (prepareDepth).
  void prepareRows(const sensing::DepthImage& depth, PreparedDepth* frame, int row_end) const;
  // Traces one segment in voxel coordinates (clipped to the grid), marking misses along it and a
  // hit at its end when `hit`. Grows the updated box (voxel coordinates).
  Trace traceRay(const double* s_vox, const double* e_vox, bool hit, bool skip_repeated_end);
  // Applies the marks of this frame to the log-odds (one update per voxel), keeps inflation and the
  // explored counter in step, and clears the marks.
  void applyMarks();
  // Sets a voxel's fixed-point log-odds, keeping the explored counter and inflation counts in step.
  void setLogOddsFixed(size_t linear, const Vec3i& idx, int16_t value);
  void addInflation(const Vec3i& idx, int delta);
  void updateEsdfChunk(const Vec3i& lo, const Vec3i& hi);
  IntegrationResult finishIntegration(IntegrationResult result);
  double esdfCorner(int x, int y, int z) const;

  MapConfig config_;
  Box3 exploration_box_;
  Box3 map_box_;
  Vec3i size_ = Vec3i::Zero();
  double inv_res_ = 10.0;
  size_t stride_x_ = 0;  // linear index step for +1 in x (y: size_.z(), z: 1)

  // Per-voxel buffers.
  size_t voxel_count_ = 0;
  VoxelPages<int16_t> log_odds_;          // fixed-point log-odds or kUnknownLogOdds
  VoxelPages<uint8_t> inflation_count_;   // occupied voxels within the inflation ball, < 255
  // Counts of 255 and more (a byte of kInflationOverflow): only where the ball holds that many
  // occupied voxels (an inflation radius of 4 voxels or more beside solid walls).
  static constexpr uint8_t kInflationOverflow = 255;
  std::unordered_map<size_t, uint32_t> inflation_overflow_;
  VoxelPages<uint16_t> esdf_sq_;          // squared centre distance (voxels^2), saturated at esdf_sat_
  VoxelPages<uint8_t> frame_marks_;       // kMarkMiss | kMarkHit of the current integration

  // Fixed-point sensor model.
  int hit_fx_ = 0, miss_fx_ = 0, min_fx_ = 0, max_fx_ = 0, occ_fx_ = 0;

  // Exploration-box voxels (centres inside the box), inclusive index ranges, and known voxels there.
  Vec3i box_lo_ = Vec3i::Zero();
  Vec3i box_hi_ = Vec3i::Constant(-1);
  size_t known_in_box_ = 0;
  size_t known_total_ = 0;
  std::vector<uint64_t> counted_;  // setCountedVoxels's set (empty: none)
  size_t counted_known_ = 0;
  // classChanges() and, per cell of 2^kChangeCellBits voxels a side, its value at the cell's last change.
  static constexpr int kChangeCellBits = 3;
  uint64_t class_changes_ = 0;
  Vec3i change_cells_ = Vec3i::Zero();
  std::vector<uint64_t> change_stamp_;

  // Inflation ball offsets (|o| <= inflation_radius_vox_).
  int inflation_radius_vox_ = 0;
  std::vector<Vec3i> ball_;

  // ESDF: saturation value (> (esdf_max_distance_m / res)^2) and sqrt lookup (metres).
  uint16_t esdf_sat_ = 1;
  std::vector<float> esdf_lut_m_;
  std::vector<uint16_t> esdf_tmp_;  // scratch of one ESDF chunk (not per map voxel)

  // Per-integration scratch.
  std::vector<uint32_t> touched_;  // first touched_count_ entries are this frame's voxels
  size_t touched_count_ = 0;
  double upd_min_[3] = {0, 0, 0};
  double upd_max_[3] = {0, 0, 0};

  // integrateDepth's frame buffer (kept to avoid a large allocation per frame).
  PreparedDepth prepared_;
};

// Reads an OctoMap .bt into a dense map (voxels at the map resolution; occupied and free).
bool readBtIntoMap(const std::string& path, OccupancyMap* map, std::string* why);

}  // namespace faep::map
