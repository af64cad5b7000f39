// faep_bandwidth_bench: per-frame encode and decode + integrate times of the four depth streams
// (raw, zstd, decimated, decimated+zstd) on the frames of one flown trajectory, interleaved frame by
// frame so that a loaded host slows every stream alike (scripts/bench-bandwidth runs it). Each
// stream has its own map, fed the same frames: the work per frame is the same, the maps must agree.
// Usage: faep_bandwidth_bench TRAJECTORY_CSV [--scene office] [--seed 1] [--camera-pixels sampled|all]
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "faep/common/timing.h"
#include "faep/map/occupancy_map.h"
#include "faep/proto/depth_codec.h"
#include "faep/service/run_config.h"
#include "faep/sim/depth_renderer.h"
#include "faep/sim/scene.h"

namespace {

using namespace faep;

struct Stream {
  const char* name;
  bool zstd, decimated;
  std::vector<double> encode_ms, decode_integrate_ms;
};

// The frame of session.create's result.frame: pixel (i, j) = pixel (i * skip, j * skip).
sensing::DepthImage decimate(const sensing::DepthImage& full, int skip) {
  const sensing::PinholeCamera d = sensing::PinholeCamera{full.width_px, full.height_px}.decimatedBy(skip);
  sensing::DepthImage out = sensing::DepthImage::Make(d.width_px, d.height_px, full.encoding);
  const uint16_t* src = reinterpret_cast<const uint16_t*>(full.data.data());
  uint16_t* dst = reinterpret_cast<uint16_t*>(out.data.data());
  for (int j = 0; j < d.height_px; ++j)
    for (int i = 0; i < d.width_px; ++i) dst[j * d.width_px + i] = src[(j * skip) * full.width_px + i * skip];
  return out;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: faep_bandwidth_bench TRAJECTORY_CSV [--scene S] [--seed N] [--camera-pixels sampled|all]\n");
    return 2;
  }
  std::string scene_name = "office", pixels = "sampled";
  uint64_t seed = 1;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--scene") scene_name = v;
    else if (k == "--seed") seed = std::stoull(v);
    else if (k == "--camera-pixels") pixels = v;
    else {
      std::fprintf(stderr, "faep_bandwidth_bench: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  sim::Scene scene;
  std::string why;
  sim::SceneOptions so;
  so.seed = seed;
  so.resolution_m = service::RunConfig{}.map.resolution_m;
  if (!sim::loadScene(scene_name, so, &scene, &why)) {
    std::fprintf(stderr, "faep_bandwidth_bench: %s\n", why.c_str());
    return 2;
  }
  const service::RunConfig config;  // the defaults sim-vehicle flies with
  sim::DepthRendererConfig rc;
  rc.camera = config.sim.camera;
  rc.max_range_m = config.sensing.max_range_m;
  sim::DepthRenderer renderer(scene.truth, rc);
  const int skip = config.sensing.pixel_skip;
  Stream streams[4] = {{"raw", false, false, {}, {}}, {"zstd", true, false, {}, {}},
                       {"decimated", false, true, {}, {}}, {"decimated+zstd", true, true, {}, {}}};
  std::vector<map::OccupancyMap> maps;
  for (int s = 0; s < 4; ++s) maps.emplace_back(config.map, scene.exploration_box);
  std::ifstream in(argv[1]);
  std::string line;
  std::getline(in, line);  // t_s,x,y,z,yaw,...
  int frames = 0;
  size_t bytes[4] = {0, 0, 0, 0};
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    double v[5];
    char comma;
    ss >> v[0] >> comma >> v[1] >> comma >> v[2] >> comma >> v[3] >> comma >> v[4];
    const Pose T_W_C = sensing::cameraPoseFromBody(Vec3(v[1], v[2], v[3]), v[4]);
    const sensing::DepthImage depth = renderer.render(T_W_C, pixels == "all" ? 1 : skip);
    for (int k = 0; k < 4; ++k) {
      const int s = (frames + k) % 4;  // rotate who goes first
      Stream& st = streams[s];
      Stopwatch sw;  // vehicle: what goes on the wire
      const sensing::DepthImage small = st.decimated ? decimate(depth, skip) : sensing::DepthImage();
      const sensing::DepthImage& img = st.decimated ? small : depth;
      const std::string wire = st.zstd ? proto::compressDepth(img) : std::string(img.data.begin(), img.data.end());
      st.encode_ms.push_back(sw.elapsedMs());
      bytes[s] += wire.size();
      sw.restart();  // server: decode (raw: the copy) + integrate, as onFrameDepth and integrateDepth do
      sensing::DepthImage got;
      got.encoding = img.encoding;
      got.width_px = img.width_px;
      got.height_px = img.height_px;
      proto::DepthWireEncoding e;
      e.zstd = st.zstd;
      if (st.zstd) {
        if (!proto::decodeDepth(reinterpret_cast<const uint8_t*>(wire.data()), wire.size(), e, &got, &why)) {
          std::fprintf(stderr, "faep_bandwidth_bench: %s: %s\n", st.name, why.c_str());
          return 1;
        }
      } else {
        got.data.assign(wire.begin(), wire.end());
      }
      const auto r = maps[s].integrateDepth(got, config.sim.camera, T_W_C, config.sensing);
      st.decode_integrate_ms.push_back(sw.elapsedMs());
      if (!r.ok) {
        std::fprintf(stderr, "faep_bandwidth_bench: %s: %s\n", st.name, r.message.c_str());
        return 1;
      }
    }
    ++frames;
  }
  bool same = true;
  for (int s = 1; s < 4; ++s) same = same && maps[s].exploredVolumeM3() == maps[0].exploredVolumeM3();
  std::printf("{\"frames\": %d, \"camera_pixels\": \"%s\", \"maps_agree\": %s, \"streams\": [", frames, pixels.c_str(),
              same ? "true" : "false");
  for (int s = 0; s < 4; ++s) {
    const Stream& st = streams[s];
    std::printf("%s{\"stream\": \"%s\", \"bytes_per_frame\": %.1f, \"encode_mean_ms\": %.4f, \"encode_median_ms\": %.4f, "
                "\"decode_integrate_mean_ms\": %.4f, \"decode_integrate_median_ms\": %.4f}",
                s ? ", " : "", st.name, frames ? static_cast<double>(bytes[s]) / frames : 0.0, mean(st.encode_ms),
                median(st.encode_ms), mean(st.decode_integrate_ms), median(st.decode_integrate_ms));
  }
  std::printf("]}\n");
  return same ? 0 : 1;
}
