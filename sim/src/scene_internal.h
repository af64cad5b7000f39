// Internals shared by the scene sources: loaded geometry, file loaders, procedural builders.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "faep/sim/scene.h"

namespace faep::sim::internal {

// Geometry of a scene file before voxelisation, in file (or, after transform, world) coordinates.
struct SceneGeometry {
  std::vector<Vec3> points;                   // point clouds: each marks its voxel
  std::vector<std::array<Vec3, 3>> triangles;  // meshes: surface voxelisation
  std::vector<Box3> boxes;                    // octree leaves: voxels with centres inside

  bool empty() const { return points.empty() && triangles.empty() && boxes.empty(); }
  Box3 bounds() const;
  // Applies p' = R p + t of a 4x4 homogeneous transform (boxes: bounding box of the corners).
  void transform(const Eigen::Matrix4d& T);
  // Marks the geometry in the grid (content outside the grid is dropped).
  void rasterise(GroundTruth* truth) const;
};

// Reads a whole file; on failure "<path>: <strerror>".
bool readFileBytes(const std::string& path, std::string* bytes, std::string* why);
// Dispatches on the extension: .pcd .ply .stl .obj .bt (case-insensitive).
bool loadGeometryFile(const std::string& path, SceneGeometry* geometry, std::string* why);
bool loadPcd(const std::string& path, SceneGeometry* geometry, std::string* why);
bool loadPly(const std::string& path, SceneGeometry* geometry, std::string* why);
bool loadStl(const std::string& path, SceneGeometry* geometry, std::string* why);
bool loadObj(const std::string& path, SceneGeometry* geometry, std::string* why);
bool loadBt(const std::string& path, SceneGeometry* geometry, std::string* why);

// Lower-case extension with the dot (".stl"), or "" when none.
std::string lowerExtension(const std::string& path);

// Built-in procedural scenes; false when the name is not one of builtinSceneNames().
bool buildBuiltinScene(const std::string& name, const SceneOptions& options, Scene* scene);
// The city (scene_city.cpp).
void buildCity(const SceneOptions& options, Scene* scene);

}  // namespace faep::sim::internal
