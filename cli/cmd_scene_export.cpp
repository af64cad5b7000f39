// `faep scene-export`: a scene's ground truth as one JSON header line plus raw occupancy bytes, for
// clients that simulate their own camera (clients/python/examples/explore_maze.py).
#include <cstdio>
#include <fstream>

#include "commands.h"
#include "faep/proto/messages.h"
#include "option_checks.h"
#include "run_setup.h"

namespace faep::cli {
namespace {

struct SceneExportArgs {
  std::string scene = "maze";
  uint64_t seed = 1;
  std::string out;
};

void runSceneExport(const SceneExportArgs& args) {
  const sim::RunConfig config = loadRunConfig("");
  const sim::Scene scene = loadSceneOrThrow(args.scene, config, args.seed);
  const auto& gt = scene.truth;
  proto::json header = {{"format", "faep-groundtruth/1"},
                        {"scene", scene.name},
                        {"size", {gt.sizeVoxels().x(), gt.sizeVoxels().y(), gt.sizeVoxels().z()}},
                        {"resolution_m", gt.resolution()},
                        {"min", {gt.bounds().min_m.x(), gt.bounds().min_m.y(), gt.bounds().min_m.z()}},
                        {"exploration_box", proto::boxToJson(scene.exploration_box)},
                        {"start_position", {scene.start_position_W.x(), scene.start_position_W.y(), scene.start_position_W.z()}},
                        {"start_yaw", scene.start_yaw_rad},
                        {"layout", "one byte per voxel (1 = occupied), x fastest, then y, then z"}};
  std::ofstream out(args.out, std::ios::binary);
  if (!out) throw CommandError("cannot write " + args.out);
  out << header.dump() << '\n';
  const std::vector<uint8_t> bytes = gt.occupancyBytes();
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw CommandError("write failed: " + args.out);
  std::printf("%s: %zu voxels -> %s\n", scene.name.c_str(), bytes.size(), args.out.c_str());
}

void setupSceneExport(CLI::App& app) {
  auto args = std::make_shared<SceneExportArgs>();
  auto* sub = app.add_subcommand("scene-export", "Write a scene's ground-truth voxels (header line + raw bytes)");
  sub->add_option("--scene", args->scene, "Built-in scene (office, outdoor, maze, city) or scene path")->capture_default_str();
  sub->add_option("--seed", args->seed, "Seed of the procedural scene")
      ->capture_default_str()
      ->check(integerIn(0, kMaxSeed));
  sub->add_option("--out", args->out, "Output file")->required();
  sub->callback([args] { runSceneExport(*args); });
}

}  // namespace

FAEP_COMMAND(scene_export, setupSceneExport);

}  // namespace faep::cli
