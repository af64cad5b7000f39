// Scene file loaders: PCD (ascii/binary), PLY (ascii/binary little endian), STL (ascii/binary),
// OBJ (through assimp) and OctoMap .bt, into SceneGeometry.
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "scene_internal.h"

namespace faep::sim::internal {

namespace {

std::vector<std::string> splitWords(const std::string& line) {
  std::istringstream is(line);
  std::vector<std::string> out;
  std::string w;
  while (is >> w) out.push_back(w);
  return out;
}

bool parseLong(const std::string& s, long* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(s.c_str(), &end, 10);
  if (errno != 0 || *end != '\0') return false;
  *v = x;
  return true;
}

bool parseDouble(const char* begin, const char* end, double* v) {
  // strtod needs a terminated string; tokens are short.
  char buf[64];
  const size_t n = static_cast<size_t>(end - begin);
  if (n == 0 || n >= sizeof(buf)) return false;
  std::memcpy(buf, begin, n);
  buf[n] = '\0';
  char* stop = nullptr;
  *v = std::strtod(buf, &stop);
  return stop == buf + n;
}

template <typename T>
T readLe(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // the build hosts are little endian
  return v;
}

// Whitespace tokeniser over a text body that knows its line number.
class TextCursor {
 public:
  TextCursor(const std::string& s, size_t pos, size_t line) : s_(s), pos_(pos), line_(line) {}
  // Next token; false at end of data.
  bool next(const char** b, const char** e) {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) {
      if (s_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= s_.size()) return false;
    const size_t start = pos_;
    while (pos_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    *b = s_.data() + start;
    *e = s_.data() + pos_;
    return true;
  }
  bool nextWord(std::string* w) {
    const char *b, *e;
    if (!next(&b, &e)) return false;
    w->assign(b, e);
    return true;
  }
  bool nextDouble(double* v) {
    const char *b, *e;
    return next(&b, &e) && parseDouble(b, e, v);
  }
  void skipLine() {
    while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
  }
  size_t line() const { return line_; }

 private:
  const std::string& s_;
  size_t pos_;
  size_t line_;
};

// Reads header lines "KEY values..." up to and including the line whose key is `last_key`.
// Returns the byte offset after that line.
bool readHeaderLines(const std::string& bytes, const std::string& path, const std::string& last_key,
                     std::vector<std::pair<size_t, std::string>>* lines, size_t* body_offset, std::string* why) {
  size_t pos = 0, line_no = 0;
  while (pos < bytes.size()) {
    size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    ++line_no;
    std::string line = bytes.substr(pos, eol - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = std::min(bytes.size(), eol + 1);
    lines->emplace_back(line_no, line);
    const auto words = splitWords(line);
    if (!words.empty() && words[0] == last_key) {
      *body_offset = pos;
      return true;
    }
    if (line_no > 200) break;
  }
  *why = path + ": header has no " + last_key + " line";
  return false;
}

}  // namespace

std::string lowerExtension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool readFileBytes(const std::string& path, std::string* bytes, std::string* why) {
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *why = path + ": " + std::strerror(errno ? errno : ENOENT);
    return false;
  }
  std::ostringstream os;
  os << in.rdbuf();
  if (in.bad()) {
    *why = path + ": " + std::strerror(errno ? errno : EIO);
    return false;
  }
  *bytes = os.str();
  return true;
}

Box3 SceneGeometry::bounds() const {
  Box3 b = Box3::Empty();
  for (const Vec3& p : points) b.expand(p);
  for (const auto& t : triangles)
    for (const Vec3& p : t) b.expand(p);
  for (const Box3& x : boxes) b.expand(x);
  return b;
}

void SceneGeometry::transform(const Eigen::Matrix4d& T) {
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const Vec3 t = T.topRightCorner<3, 1>();
  for (Vec3& p : points) p = R * p + t;
  for (auto& tri : triangles)
    for (Vec3& p : tri) p = R * p + t;
  for (Box3& x : boxes) {
    Box3 out = Box3::Empty();
    for (int c = 0; c < 8; ++c) {
      const Vec3 corner((c & 1) ? x.max_m.x() : x.min_m.x(), (c & 2) ? x.max_m.y() : x.min_m.y(),
                        (c & 4) ? x.max_m.z() : x.min_m.z());
      out.expand(R * corner + t);
    }
    x = out;
  }
}

void SceneGeometry::rasterise(GroundTruth* truth) const {
  for (const Vec3& p : points) truth->setOccupied(p);
  for (const auto& t : triangles) truth->fillTriangle(t[0], t[1], t[2]);
  const double res = truth->resolution();
  for (const Box3& b : boxes) {
    // A closed interval at least one voxel long always holds a voxel centre.
    if ((b.size_m().array() >= res * (1 - 1e-9)).all()) {
      truth->fillBox(b);
    } else {
      truth->setOccupied(Vec3(0.5 * (b.min_m + b.max_m)));
    }
  }
}

// ------------------------------------------------------------------------------------------ PCD
bool loadPcd(const std::string& path, SceneGeometry* g, std::string* why) {
  std::string bytes;
  if (!readFileBytes(path, &bytes, why)) return false;
  std::vector<std::pair<size_t, std::string>> lines;
  size_t body = 0;
  if (!readHeaderLines(bytes, path, "DATA", &lines, &body, why)) return false;

  std::vector<std::string> fields, types;
  std::vector<long> sizes, counts;
  long width = -1, height = -1, points = -1;
  std::string data;
  size_t data_line = 0;
  for (const auto& [line_no, line] : lines) {
    auto w = splitWords(line);
    if (w.empty() || w[0][0] == '#') continue;
    const std::string key = w[0];
    w.erase(w.begin());
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    auto longs = [&](std::vector<long>* out) {
      for (const auto& s : w) {
        long v;
        if (!parseLong(s, &v) || v <= 0) {
          *why = where + key + " expects positive integers, got \"" + s + "\"";
          return false;
        }
        out->push_back(v);
      }
      return true;
    };
    auto one = [&](long* out) {
      std::vector<long> v;
      if (!longs(&v)) return false;
      if (v.size() != 1) {
        *why = where + key + " expects one positive integer";
        return false;
      }
      *out = v[0];
      return true;
    };
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") fields = w;
    else if (key == "TYPE") types = w;
    else if (key == "SIZE") { if (!longs(&sizes)) return false; }
    else if (key == "COUNT") { if (!longs(&counts)) return false; }
    else if (key == "WIDTH") { if (!one(&width)) return false; }
    else if (key == "HEIGHT") { if (!one(&height)) return false; }
    else if (key == "POINTS") { if (!one(&points)) return false; }
    else if (key == "DATA") {
      if (w.size() != 1) {
        *why = where + "DATA expects one of ascii, binary";
        return false;
      }
      data = w[0];
      data_line = line_no;
    } else {
      *why = where + "unknown PCD header key \"" + key + "\"";
      return false;
    }
  }
  if (fields.empty()) {
    *why = path + ": PCD header has no FIELDS line";
    return false;
  }
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size()) {
    *why = path + ": PCD header FIELDS has " + std::to_string(fields.size()) + " entries but SIZE has " +
           std::to_string(sizes.size()) + ", TYPE " + std::to_string(types.size()) + ", COUNT " +
           std::to_string(counts.size());
    return false;
  }
  if (points < 0) {
    if (width < 0) {
      *why = path + ": PCD header has neither POINTS nor WIDTH";
      return false;
    }
    points = width * (height < 0 ? 1 : height);
  }
  // Locate x, y, z: token index (ascii) and byte offset (binary).
  int xyz_token[3] = {-1, -1, -1};
  long xyz_offset[3] = {0, 0, 0}, xyz_size[3] = {0, 0, 0};
  long tokens_per_point = 0, bytes_per_point = 0;
  for (size_t i = 0; i < fields.size(); ++i) {
    const int axis = fields[i] == "x" ? 0 : fields[i] == "y" ? 1 : fields[i] == "z" ? 2 : -1;
    if (axis >= 0) {
      if (types[i] != "F" || (sizes[i] != 4 && sizes[i] != 8) || counts[i] != 1) {
        *why = path + ": PCD field " + fields[i] + " must be TYPE F, SIZE 4 or 8, COUNT 1; got TYPE " + types[i] +
               ", SIZE " + std::to_string(sizes[i]) + ", COUNT " + std::to_string(counts[i]);
        return false;
      }
      xyz_token[axis] = static_cast<int>(tokens_per_point);
      xyz_offset[axis] = bytes_per_point;
      xyz_size[axis] = sizes[i];
    }
    tokens_per_point += counts[i];
    bytes_per_point += sizes[i] * counts[i];
  }
  if (xyz_token[0] < 0 || xyz_token[1] < 0 || xyz_token[2] < 0) {
    *why = path + ": PCD FIELDS must include x, y and z";
    return false;
  }
  g->points.reserve(g->points.size() + points);
  auto add = [&](const double* p) {
    if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) g->points.emplace_back(p[0], p[1], p[2]);
  };
  if (data == "ascii") {
    TextCursor cur(bytes, body, data_line + 1);
    std::vector<double> values(tokens_per_point);
    for (long n = 0; n < points; ++n) {
      for (long k = 0; k < tokens_per_point; ++k) {
        const char *b, *e;
        if (!cur.next(&b, &e)) {
          *why = path + ": expected " + std::to_string(points) + " points, data ends after " + std::to_string(n);
          return false;
        }
        if (!parseDouble(b, e, &values[k])) {
          *why = path + ":" + std::to_string(cur.line()) + ": expected a number, got \"" + std::string(b, e) + "\"";
          return false;
        }
      }
      const double p[3] = {values[xyz_token[0]], values[xyz_token[1]], values[xyz_token[2]]};
      add(p);
    }
  } else if (data == "binary") {
    const size_t need = static_cast<size_t>(points) * bytes_per_point;
    if (bytes.size() - body < need) {
      *why = path + ": binary data truncated: expected " + std::to_string(need) + " bytes for " +
             std::to_string(points) + " points, found " + std::to_string(bytes.size() - body);
      return false;
    }
    for (long n = 0; n < points; ++n) {
      const char* rec = bytes.data() + body + n * bytes_per_point;
      double p[3];
      for (int a = 0; a < 3; ++a)
        p[a] = xyz_size[a] == 4 ? readLe<float>(rec + xyz_offset[a]) : readLe<double>(rec + xyz_offset[a]);
      add(p);
    }
  } else if (data == "binary_compressed") {
    *why = path + ": PCD DATA binary_compressed is unsupported; save the cloud as ascii or binary";
    return false;
  } else {
    *why = path + ":" + std::to_string(data_line) + ": unknown PCD DATA \"" + data + "\" (expected ascii or binary)";
    return false;
  }
  return true;
}

// ------------------------------------------------------------------------------------------ PLY
namespace {

struct PlyProperty {
  std::string name;
  std::string type;        // scalar type, or the list's item type
  std::string count_type;  // non-empty for lists
};
struct PlyElement {
  std::string name;
  long count = 0;
  std::vector<PlyProperty> props;
};

int plyTypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

double plyReadBinary(const char* p, const std::string& t) {
  if (t == "char" || t == "int8") return readLe<int8_t>(p);
  if (t == "uchar" || t == "uint8") return readLe<uint8_t>(p);
  if (t == "short" || t == "int16") return readLe<int16_t>(p);
  if (t == "ushort" || t == "uint16") return readLe<uint16_t>(p);
  if (t == "int" || t == "int32") return readLe<int32_t>(p);
  if (t == "uint" || t == "uint32") return readLe<uint32_t>(p);
  if (t == "float" || t == "float32") return readLe<float>(p);
  return readLe<double>(p);
}

}  // namespace

bool loadPly(const std::string& path, SceneGeometry* g, std::string* why) {
  std::string bytes;
  if (!readFileBytes(path, &bytes, why)) return false;
  if (bytes.compare(0, 3, "ply") != 0) {
    *why = path + ":1: expected \"ply\" as the first line";
    return false;
  }
  std::vector<std::pair<size_t, std::string>> lines;
  size_t body = 0;
  if (!readHeaderLines(bytes, path, "end_header", &lines, &body, why)) return false;
  std::string format;
  std::vector<PlyElement> elements;
  for (const auto& [line_no, line] : lines) {
    const auto w = splitWords(line);
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    if (w.empty() || w[0] == "ply" || w[0] == "comment" || w[0] == "obj_info" || w[0] == "end_header") continue;
    if (w[0] == "format") {
      if (w.size() < 2) {
        *why = where + "format expects ascii or binary_little_endian";
        return false;
      }
      format = w[1];
    } else if (w[0] == "element") {
      long n;
      if (w.size() != 3 || !parseLong(w[2], &n) || n < 0) {
        *why = where + "expected \"element <name> <count>\"";
        return false;
      }
      elements.push_back({w[1], n, {}});
    } else if (w[0] == "property") {
      if (elements.empty()) {
        *why = where + "property before any element";
        return false;
      }
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        p.count_type = w[2];
        p.type = w[3];
        p.name = w[4];
        if (!plyTypeSize(p.count_type) || !plyTypeSize(p.type)) {
          *why = where + "unknown PLY list type in \"" + line + "\"";
          return false;
        }
      } else if (w.size() == 3) {
        p.type = w[1];
        p.name = w[2];
        if (!plyTypeSize(p.type)) {
          *why = where + "unknown PLY property type \"" + p.type + "\"";
          return false;
        }
      } else {
        *why = where + "expected \"property <type> <name>\" or \"property list <count type> <type> <name>\"";
        return false;
      }
      elements.back().props.push_back(p);
    } else {
      *why = where + "unknown PLY header keyword \"" + w[0] + "\"";
      return false;
    }
  }
  const bool ascii = format == "ascii";
  if (!ascii && format != "binary_little_endian") {
    *why = path + ": PLY format \"" + format + "\" is unsupported (expected ascii or binary_little_endian)";
    return false;
  }
  std::vector<Vec3> vertices;
  std::vector<std::vector<long>> faces;
  TextCursor cur(bytes, body, lines.back().first + 1);
  size_t off = body;
  for (const PlyElement& el : elements) {
    int xyz[3] = {-1, -1, -1};
    int face_list = -1;
    for (size_t i = 0; i < el.props.size(); ++i) {
      const auto& p = el.props[i];
      if (p.count_type.empty() && (p.name == "x" || p.name == "y" || p.name == "z")) xyz[p.name[0] - 'x'] = static_cast<int>(i);
      if (!p.count_type.empty() && (p.name == "vertex_indices" || p.name == "vertex_index")) face_list = static_cast<int>(i);
    }
    const bool is_vertex = el.name == "vertex";
    const bool is_face = el.name == "face";
    if (is_vertex && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)) {
      *why = path + ": PLY element vertex must have properties x, y and z";
      return false;
    }
    for (long n = 0; n < el.count; ++n) {
      Vec3 v = Vec3::Zero();
      std::vector<long> face;
      for (size_t i = 0; i < el.props.size(); ++i) {
        const auto& p = el.props[i];
        auto scalar = [&](const std::string& type, double* out) {
          if (ascii) {
            const char *b, *e;
            if (!cur.next(&b, &e)) {
              *why = path + ": data ends inside element " + el.name + " " + std::to_string(n);
              return false;
            }
            if (!parseDouble(b, e, out)) {
              *why = path + ":" + std::to_string(cur.line()) + ": expected a number for " + el.name + "." + p.name +
                     ", got \"" + std::string(b, e) + "\"";
              return false;
            }
            return true;
          }
          const int sz = plyTypeSize(type);
          if (off + sz > bytes.size()) {
            *why = path + ": binary data truncated inside element " + el.name + " " + std::to_string(n) + " (offset " +
                   std::to_string(off) + ")";
            return false;
          }
          *out = plyReadBinary(bytes.data() + off, type);
          off += sz;
          return true;
        };
        if (p.count_type.empty()) {
          double x;
          if (!scalar(p.type, &x)) return false;
          for (int a = 0; a < 3; ++a)
            if (static_cast<int>(i) == xyz[a]) v[a] = x;
        } else {
          double cnt;
          if (!scalar(p.count_type, &cnt)) return false;
          if (cnt < 0) {
            *why = path + ": negative list length in element " + el.name + " " + std::to_string(n);
            return false;
          }
          for (long k = 0; k < static_cast<long>(cnt); ++k) {
            double x;
            if (!scalar(p.type, &x)) return false;
            if (static_cast<int>(i) == face_list) face.push_back(static_cast<long>(x));
          }
        }
      }
      if (is_vertex) vertices.push_back(v);
      if (is_face && face_list >= 0) faces.push_back(std::move(face));
    }
  }
  if (faces.empty()) {
    g->points.insert(g->points.end(), vertices.begin(), vertices.end());
    return true;
  }
  for (size_t f = 0; f < faces.size(); ++f) {
    const auto& face = faces[f];
    for (long idx : face)
      if (idx < 0 || idx >= static_cast<long>(vertices.size())) {
        *why = path + ": face " + std::to_string(f) + " refers to vertex " + std::to_string(idx) + " but there are " +
               std::to_string(vertices.size()) + " vertices";
        return false;
      }
    if (face.size() < 3) {
      for (long idx : face) g->points.push_back(vertices[idx]);
      continue;
    }
    for (size_t k = 1; k + 1 < face.size(); ++k)  // fan triangulation
      g->triangles.push_back({vertices[face[0]], vertices[face[k]], vertices[face[k + 1]]});
  }
  return true;
}

// ------------------------------------------------------------------------------------------ STL
namespace {

bool parseAsciiStl(const std::string& bytes, const std::string& path, SceneGeometry* g, std::string* why) {
  TextCursor cur(bytes, 0, 1);
  std::string w;
  cur.nextWord(&w);  // "solid"
  cur.skipLine();    // the solid's name
  std::vector<std::array<Vec3, 3>> tris;
  auto expect = [&](const char* word) {
    if (!cur.nextWord(&w) || w != word) {
      *why = path + ":" + std::to_string(cur.line()) + ": expected \"" + word + "\", got \"" + w + "\"";
      return false;
    }
    return true;
  };
  for (;;) {
    w.clear();
    if (!cur.nextWord(&w)) {
      *why = path + ":" + std::to_string(cur.line()) + ": expected \"facet\" or \"endsolid\", got end of file";
      return false;
    }
    if (w == "endsolid") break;
    if (w != "facet") {
      *why = path + ":" + std::to_string(cur.line()) + ": expected \"facet\" or \"endsolid\", got \"" + w + "\"";
      return false;
    }
    if (!expect("normal")) return false;
    double n;
    for (int k = 0; k < 3; ++k)
      if (!cur.nextDouble(&n)) {
        *why = path + ":" + std::to_string(cur.line()) + ": expected 3 numbers after \"facet normal\"";
        return false;
      }
    if (!expect("outer") || !expect("loop")) return false;
    std::array<Vec3, 3> t;
    for (int k = 0; k < 3; ++k) {
      if (!expect("vertex")) return false;
      for (int a = 0; a < 3; ++a)
        if (!cur.nextDouble(&t[k][a])) {
          *why = path + ":" + std::to_string(cur.line()) + ": expected 3 numbers after \"vertex\"";
          return false;
        }
    }
    if (!expect("endloop") || !expect("endfacet")) return false;
    tris.push_back(t);
  }
  g->triangles.insert(g->triangles.end(), tris.begin(), tris.end());
  return true;
}

}  // namespace

bool loadStl(const std::string& path, SceneGeometry* g, std::string* why) {
  std::string bytes;
  if (!readFileBytes(path, &bytes, why)) return false;
  size_t first = 0;
  while (first < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[first]))) ++first;
  const bool binary_size_ok =
      bytes.size() >= 84 && bytes.size() >= 84 + 50ull * readLe<uint32_t>(bytes.data() + 80);
  // Some binary files (complex_office.stl) begin with "solid" too: ASCII only if it parses.
  if (bytes.compare(first, 5, "solid") == 0) {
    std::string ascii_why;
    if (parseAsciiStl(bytes, path, g, &ascii_why)) return true;
    if (!binary_size_ok) {
      *why = ascii_why;
      return false;
    }
  }
  if (bytes.size() < 84) {
    *why = path + ": binary STL needs at least 84 bytes (header + triangle count), file has " + std::to_string(bytes.size());
    return false;
  }
  const uint32_t n = readLe<uint32_t>(bytes.data() + 80);
  if (!binary_size_ok) {
    *why = path + ": binary STL declares " + std::to_string(n) + " triangles (" + std::to_string(84 + 50ull * n) +
           " bytes) but the file has " + std::to_string(bytes.size()) + " bytes";
    return false;
  }
  g->triangles.reserve(g->triangles.size() + n);
  for (uint32_t i = 0; i < n; ++i) {
    const char* rec = bytes.data() + 84 + 50ull * i + 12;  // skip the normal
    std::array<Vec3, 3> t;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) t[k][a] = readLe<float>(rec + 12 * k + 4 * a);
    g->triangles.push_back(t);
  }
  return true;
}

// ------------------------------------------------------------------------------------------ OBJ
namespace {

void collectAssimp(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, SceneGeometry* g) {
  const aiMatrix4x4 T = parent * node->mTransformation;
  for (unsigned m = 0; m < node->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
    auto vtx = [&](unsigned i) {
      const aiVector3D p = T * mesh->mVertices[i];
      return Vec3(p.x, p.y, p.z);
    };
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices == 3) {
        g->triangles.push_back({vtx(face.mIndices[0]), vtx(face.mIndices[1]), vtx(face.mIndices[2])});
      } else {
        for (unsigned k = 0; k < face.mNumIndices; ++k) g->points.push_back(vtx(face.mIndices[k]));
      }
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) collectAssimp(scene, node->mChildren[c], T, g);
}

}  // namespace

bool loadObj(const std::string& path, SceneGeometry* g, std::string* why) {
  {
    std::string probe;  // gives "path: strerror" for unreadable files
    if (!readFileBytes(path, &probe, why)) return false;
  }
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate);
  if (!scene || !scene->mRootNode) {
    *why = path + ": " + importer.GetErrorString();
    return false;
  }
  collectAssimp(scene, scene->mRootNode, aiMatrix4x4(), g);
  return true;
}

// ------------------------------------------------------------------------------------------- BT
bool loadBt(const std::string& path, SceneGeometry* g, std::string* why) {
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) {
      *why = path + ": " + std::strerror(errno ? errno : ENOENT);
      return false;
    }
  }
  octomap::OcTree tree(0.1);
  if (!tree.readBinary(path)) {
    *why = path + ": not a readable OctoMap binary (.bt) file";
    return false;
  }
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const octomap::point3d c = it.getCoordinate();
    const double h = 0.5 * it.getSize();
    Box3 b;
    b.min_m = Vec3(c.x() - h, c.y() - h, c.z() - h);
    b.max_m = Vec3(c.x() + h, c.y() + h, c.z() + h);
    g->boxes.push_back(b);
  }
  return true;
}

bool loadGeometryFile(const std::string& path, SceneGeometry* g, std::string* why) {
  const std::string ext = lowerExtension(path);
  if (ext == ".pcd") return loadPcd(path, g, why);
  if (ext == ".ply") return loadPly(path, g, why);
  if (ext == ".stl") return loadStl(path, g, why);
  if (ext == ".obj") return loadObj(path, g, why);
  if (ext == ".bt") return loadBt(path, g, why);
  *why = path + ": unsupported scene file type \"" + ext + "\" (expected .pcd, .ply, .stl, .obj or .bt)";
  return false;
}

}  // namespace faep::sim::internal
