// DepthRenderer: surface faces and a depth buffer (default), or one voxel traversal per pixel.
#include "faep/sim/depth_renderer.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

#if defined(__linux__)
#include <pthread.h>
#endif

#include "faep/common/timing.h"

namespace faep::sim {

namespace {
std::atomic<uint64_t> next_renderer_id{1};
}  // namespace

DepthRenderer::DepthRenderer(const GroundTruth& truth, const DepthRendererConfig& config)
    : truth_(truth), config_(config), id_(next_renderer_id++) {
  const auto& cam = config_.camera;
  unit_dirs_C_.resize(static_cast<size_t>(cam.width_px) * cam.height_px);
  for (int v = 0; v < cam.height_px; ++v)
    for (int u = 0; u < cam.width_px; ++u)
      unit_dirs_C_[static_cast<size_t>(v) * cam.width_px + u] = cam.rayAtUnitDepth(u, v).normalized();
  if (config_.use_raycast) return;
  // Surface faces: faces of occupied voxels whose neighbour inside the grid is free (a face on the
  // grid boundary can only be entered from outside the grid, where no camera is). Per orientation
  // and slice, the 2-D mask of faces is merged greedily into rectangles.
  const Vec3i n = truth_.sizeVoxels();
  const double res = truth_.resolution();
  const Vec3 gmin = truth_.bounds().min_m;
  std::vector<uint8_t> mask;
  for (int axis = 0; axis < 3; ++axis) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    for (int sign = 0; sign < 2; ++sign) {
      const int step = sign ? 1 : -1;
      for (int slice = 0; slice < n[axis]; ++slice) {
        const int nb_slice = slice + step;
        if (nb_slice < 0 || nb_slice >= n[axis]) continue;
        mask.assign(static_cast<size_t>(n[a1]) * n[a2], 0);
        bool any = false;
        for (int j = 0; j < n[a2]; ++j)
          for (int i = 0; i < n[a1]; ++i) {
            Vec3i idx;
            idx[axis] = slice;
            idx[a1] = i;
            idx[a2] = j;
            if (!truth_.occupied(idx)) continue;
            Vec3i nb = idx;
            nb[axis] = nb_slice;
            if (truth_.occupied(nb)) continue;
            mask[static_cast<size_t>(j) * n[a1] + i] = 1;
            any = true;
            ++face_count_;
          }
        if (!any) continue;
        const double plane = gmin[axis] + (slice + (sign ? 1 : 0)) * res;
        for (int j = 0; j < n[a2]; ++j)
          for (int i = 0; i < n[a1]; ++i) {
            if (!mask[static_cast<size_t>(j) * n[a1] + i]) continue;
            int w = 1;
            while (i + w < n[a1] && mask[static_cast<size_t>(j) * n[a1] + i + w]) ++w;
            int h = 1;
            for (; j + h < n[a2]; ++h) {
              bool row = true;
              for (int k = 0; k < w && row; ++k) row = mask[static_cast<size_t>(j + h) * n[a1] + i + k] != 0;
              if (!row) break;
            }
            for (int jj = j; jj < j + h; ++jj)
              for (int k = 0; k < w; ++k) mask[static_cast<size_t>(jj) * n[a1] + i + k] = 0;
            Rect r;
            r.axis = static_cast<uint8_t>(axis);
            r.positive = sign == 1;
            r.plane_m = plane;
            r.lo1 = gmin[a1] + i * res;
            r.hi1 = gmin[a1] + (i + w) * res;
            r.lo2 = gmin[a2] + j * res;
            r.hi2 = gmin[a2] + (j + h) * res;
            rects_.push_back(r);
          }
      }
    }
  }
}

sensing::DepthImage DepthRenderer::render(const Pose& T_W_C, int pixel_stride) const {
  const int stride = std::max(1, pixel_stride);
  return config_.use_raycast ? renderRaycast(T_W_C, stride) : renderFaces(T_W_C, stride);
}

sensing::DepthImage DepthRenderer::renderRaycast(const Pose& T_W_C, int stride) const {
  const auto& cam = config_.camera;
  auto img = sensing::DepthImage::Make(cam.width_px, cam.height_px, sensing::DepthEncoding::k16UC1);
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
  if (config_.threads <= 1) {
    renderRows(0, cam.height_px);
  } else {
    const int mid = (cam.height_px / 2 / stride) * stride;
    std::thread worker(renderRows, mid, cam.height_px);
    renderRows(0, mid);
    worker.join();
  }
  return img;
}

sensing::DepthImage DepthRenderer::renderFaces(const Pose& T_W_C, int stride) const {
  const auto& cam = config_.camera;
  auto img = sensing::DepthImage::Make(cam.width_px, cam.height_px, sensing::DepthEncoding::k16UC1);
  const Vec3 o = T_W_C.translation();
  if (truth_.occupied(o)) return img;  // inside an obstacle: nothing returns
  const Eigen::Matrix3d R_W_C = T_W_C.linear();
  const Eigen::Matrix3d R_C_W = R_W_C.transpose();
  const double range = config_.max_range_m;

  // Sampled pixels: world ray directions and their inverses (one array per axis, so the per-pixel
  // loop below reads only the axes it needs), and the depth buffer of ranges.
  const int cols = (cam.width_px + stride - 1) / stride;
  const int rows = (cam.height_px + stride - 1) / stride;
  const size_t n_px = static_cast<size_t>(cols) * rows;
  // Per-thread scratch, reused across frames (fresh buffers every frame cost page faults).
  thread_local std::vector<double> dir_buf, inv_buf, best;
  dir_buf.resize(3 * n_px);
  inv_buf.resize(3 * n_px);
  best.assign(n_px, std::numeric_limits<double>::infinity());
  double* const dir_W[3] = {dir_buf.data(), dir_buf.data() + n_px, dir_buf.data() + 2 * n_px};
  double* const inv_W[3] = {inv_buf.data(), inv_buf.data() + n_px, inv_buf.data() + 2 * n_px};
  // The sampled pixels' unit camera rays, contiguous (per thread, for this renderer and stride).
  thread_local SampledRays sampled;
  if (sampled.renderer_id != id_ || sampled.stride != stride) {
    sampled.renderer_id = id_;
    sampled.stride = stride;
    sampled.dirs_C.clear();
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c)
        sampled.dirs_C.push_back(unit_dirs_C_[static_cast<size_t>(r * stride) * cam.width_px + c * stride]);
  }
  const Vec3* dirs_C = sampled.dirs_C.data();
  auto setupRows = [&](int r_begin, int r_end) {
    const size_t k0 = static_cast<size_t>(r_begin) * cols, k1 = static_cast<size_t>(r_end) * cols;
    for (size_t k = k0; k < k1; ++k) {
      const Vec3 d = R_W_C * dirs_C[k];
      dir_W[0][k] = d[0];
      dir_W[1][k] = d[1];
      dir_W[2][k] = d[2];
    }
    // Separate loops over contiguous arrays, so the divisions can go two at a time.
    for (int a = 0; a < 3; ++a) {
      const double* d = dir_W[a];
      double* inv = inv_W[a];
      size_t k = k0;
#if defined(__SSE2__)
      // Two at a time: 1 / d, and +inf where d is +-0 (the division gives +-inf there, no trap).
      const __m128d one = _mm_set1_pd(1.0), zero = _mm_setzero_pd();
      const __m128d inf = _mm_set1_pd(std::numeric_limits<double>::infinity());
      for (; k + 2 <= k1; k += 2) {
        const __m128d dv = _mm_loadu_pd(d + k);
        const __m128d q = _mm_div_pd(one, dv);
        const __m128d is_zero = _mm_cmpeq_pd(dv, zero);
        _mm_storeu_pd(inv + k, _mm_or_pd(_mm_and_pd(is_zero, inf), _mm_andnot_pd(is_zero, q)));
      }
#endif
      for (; k < k1; ++k) inv[k] = d[k] != 0.0 ? 1.0 / d[k] : std::numeric_limits<double>::infinity();
    }
  };

  // Rectangles facing the camera within range, clipped to the range cube around the camera.
  struct Candidate {
    const Rect* rect;
    double lo1, hi1, lo2, hi2;
    int r0, r1;          // pixel-lattice rows covered
    int np;              // projected polygon (image coordinates), convex
    double pu[8], pv[8];
  };
  std::vector<Candidate> candidates;
  for (const Rect& rect : rects_) {
    const int axis = rect.axis, a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    const double dp = rect.plane_m - o[axis];
    // Back faces: the camera must be on the free side of the plane.
    if (rect.positive ? dp >= 0 : dp <= 0) continue;
    if (std::fabs(dp) > range) continue;
    Candidate c{&rect, std::max(rect.lo1, o[a1] - range), std::min(rect.hi1, o[a1] + range),
                std::max(rect.lo2, o[a2] - range), std::min(rect.hi2, o[a2] + range), 0, rows - 1, 0, {}, {}};
    if (c.lo1 > c.hi1 || c.lo2 > c.hi2) continue;
    // Nearest point of the clipped rectangle within range?
    const double d1 = std::max({c.lo1 - o[a1], 0.0, o[a1] - c.hi1});
    const double d2 = std::max({c.lo2 - o[a2], 0.0, o[a2] - c.hi2});
    if (dp * dp + d1 * d1 + d2 * d2 > range * range) continue;
    // Clip the rectangle against the near plane z_C > eps, project, bounding box.
    Vec3 poly[8];
    int np = 0;
    Vec3 corners[4];
    for (int k = 0; k < 4; ++k) {
      Vec3 corner;
      corner[axis] = rect.plane_m;
      corner[a1] = (k == 1 || k == 2) ? c.hi1 : c.lo1;
      corner[a2] = (k >= 2) ? c.hi2 : c.lo2;
      corners[k] = R_C_W * (corner - o);
    }
    constexpr double kNear = 1e-3;
    for (int k = 0; k < 4; ++k) {
      const Vec3& p = corners[k];
      const Vec3& q = corners[(k + 1) % 4];
      if (p.z() > kNear) poly[np++] = p;
      if ((p.z() > kNear) != (q.z() > kNear)) poly[np++] = p + (q - p) * ((kNear - p.z()) / (q.z() - p.z()));
    }
    if (np == 0) continue;
    double umin = 1e30, umax = -1e30, vmin = 1e30, vmax = -1e30;
    c.np = np;
    for (int k = 0; k < np; ++k) {
      c.pu[k] = cam.fx_px * poly[k].x() / poly[k].z() + cam.cx_px;
      c.pv[k] = cam.fy_px * poly[k].y() / poly[k].z() + cam.cy_px;
      umin = std::min(umin, c.pu[k]);
      umax = std::max(umax, c.pu[k]);
      vmin = std::min(vmin, c.pv[k]);
      vmax = std::max(vmax, c.pv[k]);
    }
    if (umax + 0.5 < 0 || umin - 0.5 > (cols - 1) * stride) continue;
    c.r0 = std::max(0, static_cast<int>(std::ceil((vmin - 0.5) / stride)));
    c.r1 = std::min(rows - 1, static_cast<int>(std::floor((vmax + 0.5) / stride)));
    if (c.r0 > c.r1) continue;
    candidates.push_back(c);
  }

  // Bands of rows: a band's pixel arrays stay in cache while every rectangle is drawn into it.
  constexpr int kBandRows = 8;
  auto renderBand = [&](int r_begin, int r_end) {
    setupRows(r_begin, r_end);
    for (const Candidate& c : candidates) {
      if (c.r1 < r_begin || c.r0 >= r_end) continue;
      const Rect& rect = *c.rect;
      const int axis = rect.axis, a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      const double dp = rect.plane_m - o[axis];
      const int r0 = std::max(c.r0, r_begin), r1 = std::min(c.r1, r_end - 1);
      for (int r = r0; r <= r1; ++r) {
        // Span of the convex projected polygon on this row (scanline). Pixels whose ray meets the
        // rectangle lie inside the projection; half a pixel of slack absorbs round-off, and the
        // per-pixel test below decides exactly.
        const double v = r * stride;
        double ul = 1e30, ur = -1e30;
        for (int k = 0; k < c.np; ++k) {
          const int k2 = (k + 1) % c.np;
          const double va = c.pv[k], vb = c.pv[k2];
          if (std::fabs(v - va) <= 0.5) {
            ul = std::min(ul, c.pu[k]);
            ur = std::max(ur, c.pu[k]);
          }
          if (va == vb || v < std::min(va, vb) || v > std::max(va, vb)) continue;
          const double u = c.pu[k] + (v - va) / (vb - va) * (c.pu[k2] - c.pu[k]);
          ul = std::min(ul, u);
          ur = std::max(ur, u);
        }
        ul -= 0.5;
        ur += 0.5;
        if (ul > ur) continue;
        const int c0 = std::max(0, static_cast<int>(std::ceil(ul / stride)));
        const int c1 = std::min(cols - 1, static_cast<int>(std::floor(ur / stride)));
        const size_t row = static_cast<size_t>(r) * cols;
        const double* inv = inv_W[axis];
        const double* d1 = dir_W[a1];
        const double* d2 = dir_W[a2];
        for (int col = c0; col <= c1; ++col) {
          const size_t k = row + col;
          const double t = dp * inv[k];
          if (!(t > 0.0) || t >= best[k]) continue;
          const double h1 = o[a1] + t * d1[k];
          const double h2 = o[a2] + t * d2[k];
          if (h1 < c.lo1 || h1 > c.hi1 || h2 < c.lo2 || h2 > c.hi2) continue;
          best[k] = t;
        }
      }
    }
  };
  auto renderRows = [&](int r_begin, int r_end) {
    for (int r = r_begin; r < r_end; r += kBandRows) renderBand(r, std::min(r + kBandRows, r_end));
  };
  if (config_.threads <= 1 || rows < 2) {
    renderRows(0, rows);
  } else {
    std::thread worker(renderRows, rows / 2, rows);
    renderRows(0, rows / 2);
    worker.join();
  }

  uint8_t* out = img.data.data();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double t = best[static_cast<size_t>(r) * cols + c];
      if (!(t <= range)) continue;
      const size_t i = static_cast<size_t>(r * stride) * cam.width_px + c * stride;
      // std::round for 0 <= x < 2^52 without the library call: x - trunc(x) is exact there.
      const double x = t * dirs_C[static_cast<size_t>(r) * cols + c].z() * 1000.0;
      if (x >= 65535.0) {
        const uint16_t px = 65535;
        std::memcpy(out + 2 * i, &px, 2);
        continue;
      }
      const int64_t whole = static_cast<int64_t>(x);
      const double mm = static_cast<double>(whole) + (x - static_cast<double>(whole) >= 0.5 ? 1.0 : 0.0);
      const uint16_t px = static_cast<uint16_t>(mm);
      std::memcpy(out + 2 * i, &px, 2);
    }
  return img;
}

AheadRenderer::AheadRenderer(const DepthRenderer& renderer, int pixel_stride, bool enabled, FramePrep prep,
                             int max_ahead)
    : renderer_(renderer), stride_(pixel_stride), prep_(std::move(prep)), max_ahead_(std::max(1, max_ahead)) {
  if (enabled) worker_ = std::thread([this] { work(); });
}

AheadRenderer::~AheadRenderer() {
  if (!worker_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  worker_.join();
}

std::shared_ptr<AheadRenderer::Job> AheadRenderer::newJob(const Pose& pose) {
  auto job = std::make_shared<Job>();
  job->pose = pose;
  if (!spare_.empty()) {
    job->prepared = std::move(spare_.back());
    spare_.pop_back();
  }
  return job;
}

void AheadRenderer::recycle(Job* job) {
  if (spare_.size() < static_cast<size_t>(max_ahead_) + 1) spare_.push_back(std::move(job->prepared));
}

void AheadRenderer::dropFrom(size_t keep) {
  // A running job finishes and is discarded by the worker.
  for (size_t i = keep; i < queue_.size(); ++i)
    if (!queue_[i]->running) recycle(queue_[i].get());
  queue_.resize(keep);
}

void AheadRenderer::request(const std::vector<Pose>& poses) {
  if (!worker_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const size_t want = std::min(poses.size(), static_cast<size_t>(max_ahead_));
    size_t keep = 0;
    while (keep < queue_.size() && keep < want && queue_[keep]->pose.matrix() == poses[keep].matrix()) ++keep;
    dropFrom(keep);
    for (size_t i = keep; i < want; ++i) queue_.push_back(newJob(poses[i]));
  }
  cv_.notify_all();
}

sensing::DepthImage AheadRenderer::take(const Pose& T_W_C, double* render_ms, bool* ahead,
                                       map::PreparedDepth* prepared, double* prep_ms, bool* waited) {
  if (waited) *waited = false;
  if (worker_.joinable()) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!queue_.empty() && queue_.front()->pose.matrix() == T_W_C.matrix()) {
      const std::shared_ptr<Job> job = queue_.front();
      if (waited) *waited = !job->done;
      cv_.wait(lock, [&] { return job->done; });
      queue_.pop_front();
      if (render_ms) *render_ms = job->render_ms;
      if (ahead) *ahead = true;
      if (prep_ && prepared) {
        std::swap(*prepared, job->prepared);
        if (prep_ms) *prep_ms = job->prep_ms;
      }
      recycle(job.get());
      return std::move(job->frame);
    }
    dropFrom(0);  // not the frame expected: the list is stale
  }
  Stopwatch sw;
  sensing::DepthImage img = renderer_.render(T_W_C, stride_);
  if (render_ms) *render_ms = sw.elapsedMs();
  if (ahead) *ahead = false;
  if (prep_ && prepared) {
    Stopwatch prep_sw;
    prep_(img, T_W_C, prepared, true);
    if (prep_ms) *prep_ms = prep_sw.elapsedMs();
  }
  return img;
}

void AheadRenderer::work() {
#if defined(__linux__)
  pthread_setname_np(pthread_self(), "faep-render");  // tells the threads apart in perf and top
#endif
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    std::shared_ptr<Job> job;
    bool next = false;
    cv_.wait(lock, [&] {
      if (stop_) return true;
      for (size_t i = 0; i < queue_.size(); ++i)
        if (!queue_[i]->done && !queue_[i]->running) {
          job = queue_[i];
          // The caller takes the front frame next; the one behind it counts as next too while the
          // front one waits, done, for the caller. Frames further back: the caller is busy elsewhere.
          next = i <= 1;
          return true;
        }
      return false;
    });
    if (stop_) return;
    job->running = true;
    lock.unlock();
    Stopwatch sw;
    sensing::DepthImage img = renderer_.render(job->pose, stride_);
    const double ms = sw.elapsedMs();
    double prep_ms = 0.0;
    if (prep_) {
      Stopwatch prep_sw;
      prep_(img, job->pose, &job->prepared, next);
      prep_ms = prep_sw.elapsedMs();
    }
    lock.lock();
    job->frame = std::move(img);
    job->render_ms = ms;
    job->prep_ms = prep_ms;
    job->running = false;
    job->done = true;
    // A job dropped while it ran is no longer queued: keep only its buffers.
    if (std::find(queue_.begin(), queue_.end(), job) == queue_.end()) recycle(job.get());
    cv_.notify_all();
  }
}

}  // namespace faep::sim
