// loadScene (built-in names, manifests, bare files) and the observable voxel set.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "mini_json.h"
#include "scene_internal.h"

namespace faep::sim {

namespace {

using internal::SceneGeometry;

std::string joinNames() {
  std::string s;
  for (const auto& n : builtinSceneNames()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

std::string directoryOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

std::string stemOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  const size_t dot = base.find_last_of('.');
  return dot == std::string::npos ? base : base.substr(0, dot);
}

// Field readers: false with "<file>: field "<name>" must be ..., got ..." on a type mismatch.
struct ManifestReader {
  std::string file;
  std::string* why;

  bool fail(const std::string& field, const std::string& must, const json::Value& got) const {
    *why = file + ": field \"" + field + "\" must be " + must + ", got " + json::describe(got);
    return false;
  }
  const json::Value* required(const json::Value& obj, const std::string& field, const std::string& path) const {
    const json::Value* v = obj.find(field);
    if (!v) *why = file + ": missing required field \"" + path + "\"";
    return v;
  }
  bool number(const json::Value& v, const std::string& field, double* out) const {
    if (v.type != json::Type::kNumber) return fail(field, "a number", v);
    *out = v.number;
    return true;
  }
  bool vec3(const json::Value& v, const std::string& field, Vec3* out) const {
    const std::string must = "an array of 3 numbers";
    if (v.type != json::Type::kArray || v.array.size() != 3) return fail(field, must, v);
    for (int a = 0; a < 3; ++a) {
      if (v.array[a].type != json::Type::kNumber) {
        *why = file + ": field \"" + field + "\" must be " + must + ", got " + json::describe(v.array[a]) +
               " at index " + std::to_string(a);
        return false;
      }
      (*out)[a] = v.array[a].number;
    }
    return true;
  }
  bool matrix4(const json::Value& v, const std::string& field, Eigen::Matrix4d* out) const {
    const std::string must = "a 4x4 row-major matrix (an array of 4 arrays of 4 numbers)";
    if (v.type != json::Type::kArray || v.array.size() != 4) return fail(field, must, v);
    for (int r = 0; r < 4; ++r) {
      const json::Value& row = v.array[r];
      if (row.type != json::Type::kArray || row.array.size() != 4) {
        *why = file + ": field \"" + field + "\" must be " + must + ", got " + json::describe(row) + " as row " +
               std::to_string(r);
        return false;
      }
      for (int c = 0; c < 4; ++c) {
        if (row.array[c].type != json::Type::kNumber) {
          *why = file + ": field \"" + field + "\" must be " + must + ", got " + json::describe(row.array[c]) +
                 " at [" + std::to_string(r) + "][" + std::to_string(c) + "]";
          return false;
        }
        (*out)(r, c) = row.array[c].number;
      }
    }
    if ((out->row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
      *why = file + ": field \"" + field + "\" must have [0, 0, 0, 1] as its last row";
      return false;
    }
    return true;
  }
};

bool checkOptions(const SceneOptions& o, std::string* why) {
  std::ostringstream os;
  if (!(o.resolution_m > 0.0) || !std::isfinite(o.resolution_m) || o.resolution_m > 2.0)
    os << "scene resolution_m = " << o.resolution_m << " must be in (0, 2]";
  else if (!(o.margin_m >= 0.0) || !std::isfinite(o.margin_m))
    os << "scene margin_m = " << o.margin_m << " must be >= 0";
  if (os.str().empty()) return true;
  *why = os.str();
  return false;
}

// Ground truth over the box grown by the margin, on the box's lattice, with the geometry in it.
void buildTruth(const SceneGeometry& g, const Box3& box, const SceneOptions& o, const double* ground_plane_z,
                GroundTruth* truth) {
  Box3 bounds = box;
  bounds.min_m -= Vec3::Constant(o.margin_m);
  bounds.max_m += Vec3::Constant(o.margin_m);
  *truth = GroundTruth(bounds, o.resolution_m, box.min_m);
  g.rasterise(truth);
  if (ground_plane_z) {
    // One voxel-thick slab just below the plane (at least 0.1 m), over the box's xy extent.
    Box3 slab;
    slab.min_m = Vec3(box.min_m.x(), box.min_m.y(), *ground_plane_z - std::max(0.1, o.resolution_m));
    slab.max_m = Vec3(box.max_m.x(), box.max_m.y(), *ground_plane_z);
    truth->fillBox(slab);
  }
}

bool loadManifest(const std::string& path, const SceneOptions& o, Scene* scene, std::string* why) {
  std::string text;
  if (!internal::readFileBytes(path, &text, why)) return false;
  json::Value root;
  std::string parse_why;
  if (!json::parse(text, &root, &parse_why)) {
    *why = path + ": " + parse_why;
    return false;
  }
  ManifestReader r{path, why};
  if (root.type != json::Type::kObject) {
    *why = path + ": the manifest must be a JSON object, got " + json::describe(root);
    return false;
  }
  std::string name = stemOf(path);
  if (const json::Value* v = root.find("name")) {
    if (v->type != json::Type::kString) return r.fail("name", "a string", *v);
    name = v->string;
  }
  const json::Value* file = r.required(root, "file", "file");
  if (!file) return false;
  if (file->type != json::Type::kString || file->string.empty()) return r.fail("file", "a non-empty string", *file);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  if (const json::Value* v = root.find("world_from_file"))
    if (!r.matrix4(*v, "world_from_file", &T)) return false;
  double ground_z = 0.0;
  const json::Value* ground = root.find("ground_plane_z");
  if (ground && ground->type != json::Type::kNull && !r.number(*ground, "ground_plane_z", &ground_z)) return false;
  Box3 box;
  const json::Value* bmin = r.required(root, "box_min", "box_min");
  if (!bmin || !r.vec3(*bmin, "box_min", &box.min_m)) return false;
  const json::Value* bmax = r.required(root, "box_max", "box_max");
  if (!bmax || !r.vec3(*bmax, "box_max", &box.max_m)) return false;
  for (int a = 0; a < 3; ++a)
    if (!(box.max_m[a] > box.min_m[a])) {
      *why = path + ": field \"box_max\" must be greater than \"box_min\" on every axis (axis " +
             std::string(1, "xyz"[a]) + ": " + std::to_string(box.min_m[a]) + " >= " + std::to_string(box.max_m[a]) + ")";
      return false;
    }
  const json::Value* start = r.required(root, "start", "start");
  if (!start) return false;
  if (start->type != json::Type::kObject) return r.fail("start", "an object with \"position\" and \"yaw\"", *start);
  const json::Value* pos = r.required(*start, "position", "start.position");
  if (!pos || !r.vec3(*pos, "start.position", &scene->start_position_W)) return false;
  const json::Value* yaw = r.required(*start, "yaw", "start.yaw");
  if (!yaw || !r.number(*yaw, "start.yaw", &scene->start_yaw_rad)) return false;
  if (!box.contains(scene->start_position_W)) {
    *why = path + ": field \"start.position\" must lie inside the box [box_min, box_max]";
    return false;
  }

  const std::string file_path = file->string[0] == '/' ? file->string : directoryOf(path) + file->string;
  const std::string ext = internal::lowerExtension(file_path);
  if (ext != ".pcd" && ext != ".ply" && ext != ".stl" && ext != ".obj" && ext != ".bt") {
    *why = path + ": field \"file\" must name a .pcd, .ply, .stl, .obj or .bt file, got \"" + file->string + "\"";
    return false;
  }
  SceneGeometry g;
  if (!internal::loadGeometryFile(file_path, &g, why)) return false;
  g.transform(T);
  scene->name = name;
  scene->source = path;
  scene->exploration_box = box;
  buildTruth(g, box, o, ground && ground->type != json::Type::kNull ? &ground_z : nullptr, &scene->truth);
  return true;
}

bool loadBareFile(const std::string& path, const SceneOptions& o, Scene* scene, std::string* why) {
  SceneGeometry g;
  if (!internal::loadGeometryFile(path, &g, why)) return false;
  if (g.empty()) {
    *why = path + ": the file holds no points or faces";
    return false;
  }
  Box3 box = g.bounds();
  box.min_m.z() = 0.0;
  box.max_m.z() = std::max(box.max_m.z(), 1.0);
  for (int a = 0; a < 2; ++a)  // a flat cloud still gets a box
    if (box.max_m[a] - box.min_m[a] < o.resolution_m) box.max_m[a] = box.min_m[a] + o.resolution_m;
  scene->name = stemOf(path);
  scene->source = path;
  scene->exploration_box = box;
  buildTruth(g, box, o, nullptr, &scene->truth);
  scene->start_yaw_rad = 0.0;
  const Vec3 centre = 0.5 * (box.min_m + box.max_m);
  scene->start_position_W = centre;
  constexpr double kClearance = 0.5;
  if (!scene->truth.collides(centre, kClearance)) return true;
  // Nearest voxel centre in the box with kClearance of free space around it.
  const GroundTruth& t = scene->truth;
  std::vector<std::pair<double, Vec3i>> candidates;
  const Vec3i lo = t.worldToIndex(box.min_m + Vec3::Constant(1e-6)), hi = t.worldToIndex(box.max_m - Vec3::Constant(1e-6));
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const Vec3i idx(x, y, z);
        if (!t.occupied(idx)) candidates.emplace_back((t.indexToWorld(idx) - centre).squaredNorm(), idx);
      }
  std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) {
    return a.first < b.first || (a.first == b.first && std::lexicographical_compare(a.second.data(), a.second.data() + 3,
                                                                                     b.second.data(), b.second.data() + 3));
  });
  for (const auto& c : candidates)
    if (!t.collides(t.indexToWorld(c.second), kClearance)) {
      scene->start_position_W = t.indexToWorld(c.second);
      return true;
    }
  return true;  // no clear spot: keep the centre
}

}  // namespace

bool loadScene(const std::string& name_or_path, const SceneOptions& options, Scene* scene, std::string* why) {
  std::string local_why;
  if (!why) why = &local_why;
  if (!checkOptions(options, why)) return false;
  Scene out;
  if (internal::buildBuiltinScene(name_or_path, options, &out)) {
    *scene = std::move(out);
    return true;
  }
  const std::string ext = internal::lowerExtension(name_or_path);
  bool ok = false;
  if (ext == ".json") {
    ok = loadManifest(name_or_path, options, &out, why);
  } else if (ext == ".pcd" || ext == ".ply" || ext == ".stl" || ext == ".obj" || ext == ".bt") {
    ok = loadBareFile(name_or_path, options, &out, why);
  } else {
    *why = "unknown scene \"" + name_or_path + "\": not a built-in scene (" + joinNames() +
           ") and a scene path must end in .json, .pcd, .ply, .stl, .obj or .bt";
    return false;
  }
  if (ok) *scene = std::move(out);
  return ok;
}

}  // namespace faep::sim
