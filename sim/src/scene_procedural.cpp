// Built-in procedural scenes (office, outdoor, maze; city in scene_city.cpp), deterministic by seed.
#include <algorithm>
#include <cmath>

#include "scene_builder.h"

namespace faep::sim::internal {

namespace {

// ---------------------------------------------------------------------------------------- office
void buildOffice(const SceneOptions& o, Scene* s) {
  Builder b(s, o.seed);
  const double H = 2.0, X0 = -15, X1 = 15, Y0 = -8, Y1 = 8;
  b.frame(makeBox(X0, Y0, 0, X1, Y1, H), o, true);
  constexpr double kCorridorHalf = 1.3;  // corridor |y| < 1.3 (2.6 m wide)
  constexpr double kDoorDepth = 1.6;      // keep-out depth in front of doors
  // Corridor walls y in [1.3, 1.5] and [-1.5, -1.3].
  b.box(X0, kCorridorHalf, 0, X1, kCorridorHalf + kWall, H);
  b.box(X0, -kCorridorHalf - kWall, 0, X1, -kCorridorHalf, H);

  for (int side = 0; side < 2; ++side) {  // 0: north (y > 0), 1: south
    const double y_wall_in = side == 0 ? kCorridorHalf + kWall : -kCorridorHalf - kWall;  // room face of corridor wall
    const double y_wall_mid0 = side == 0 ? kCorridorHalf : -kCorridorHalf;
    const double y_far = side == 0 ? Y1 : Y0;
    const double sgn = side == 0 ? 1.0 : -1.0;
    // Room partition along x.
    const int n = b.uniformInt(4, 6);
    const double free_len = (X1 - X0) - kWall * (n - 1);
    constexpr double kMinRoom = 3.5;
    std::vector<double> w(n);
    double wsum = 0;
    for (double& v : w) wsum += (v = b.uniform(0.5, 1.5));
    std::vector<std::pair<double, double>> rooms;  // x extents of the free interior
    double x = X0;
    for (int i = 0; i < n; ++i) {
      double x_end = i + 1 == n ? X1 : snap(x + kMinRoom + (free_len - kMinRoom * n) * w[i] / wsum);
      rooms.emplace_back(x, x_end);
      if (i + 1 < n) {
        b.box(x_end, y_wall_in, 0, x_end + kWall, y_far, H);  // partition wall
        x = x_end + kWall;
      }
    }
    b.clearPlacements();
    std::vector<Rect> room_rects;
    for (int i = 0; i < n; ++i) {
      const auto [rx0, rx1] = rooms[i];
      Rect room{rx0, std::min(y_wall_in, y_far), rx1, std::max(y_wall_in, y_far)};
      room_rects.push_back(room);
      // Door onto the corridor.
      const double dw = snap(b.uniform(1.3, 1.6));
      const double dc = snap(b.uniform(rx0 + 0.4 + dw / 2, rx1 - 0.4 - dw / 2));
      b.carve(dc - dw / 2, y_wall_mid0 - 0.01 * sgn, 0, dc + dw / 2, y_wall_in + 0.01 * sgn, H);
      const double ky0 = y_wall_in, ky1 = y_wall_in + sgn * kDoorDepth;
      b.keepOut({dc - dw / 2 - 0.2, std::min(ky0, ky1), dc + dw / 2 + 0.2, std::max(ky0, ky1)});
    }
    // Doorways between neighbouring rooms (at least one per side).
    const int forced = b.uniformInt(0, n - 2);
    for (int i = 0; i + 1 < n; ++i) {
      if (i != forced && !b.coin(0.4)) continue;
      const double xw = rooms[i].second;  // partition x in [xw, xw + kWall]
      const double dw = snap(b.uniform(1.3, 1.5));
      const double depth_lo = std::min(y_wall_in, y_far) + 0.6 + dw / 2, depth_hi = std::max(y_wall_in, y_far) - 0.6 - dw / 2;
      const double dc = snap(b.uniform(depth_lo, depth_hi));
      b.carve(xw - 0.01, dc - dw / 2, 0, xw + kWall + 0.01, dc + dw / 2, H);
      b.keepOut({xw - kDoorDepth, dc - dw / 2 - 0.2, xw + kWall + kDoorDepth, dc + dw / 2 + 0.2});
    }
    // Furniture per room.
    for (const Rect& room : room_rects) {
      // Cabinets (1.8 m) flush against the far wall, 1.2 m apart.
      const int cabinets = b.uniformInt(1, 2);
      for (int c = 0, tries = 0; c < cabinets && tries < 50; ++tries) {
        const double len = 1.0, depth = 0.5;
        const double cx = snap(b.uniform(room.x0, room.x1 - len));
        Rect r = side == 0 ? Rect{cx, Y1 - depth, cx + len, Y1} : Rect{cx, Y0, cx + len, Y0 + depth};
        if (b.place(r, 1.2, room)) {
          b.prism(r, 0, 1.8);
          ++c;
        }
      }
      // Desks (0.75 m), anywhere 0.6 m from the walls.
      const int desks = b.uniformInt(1, 3);
      const Rect desk_area = room.grown(-0.6);
      for (int c = 0, tries = 0; c < desks && tries < 80; ++tries) {
        const bool along_x = b.coin(0.5);
        const double lx = along_x ? 1.4 : 0.7, ly = along_x ? 0.7 : 1.4;
        const double dx = snap(b.uniform(desk_area.x0, desk_area.x1 - lx));
        const double dy = snap(b.uniform(desk_area.y0, desk_area.y1 - ly));
        Rect r{dx, dy, dx + lx, dy + ly};
        if (b.place(r, 1.2, desk_area)) {
          b.prism(r, 0, 0.75);
          ++c;
        }
      }
      // A pillar (full height) in some rooms, 1.2 m from walls and furniture.
      if (b.coin(0.5)) {
        const Rect area = room.grown(-1.2);
        for (int tries = 0; tries < 40 && area.x1 - area.x0 > 0.4 && area.y1 - area.y0 > 0.4; ++tries) {
          const double px = snap(b.uniform(area.x0, area.x1 - 0.4)), py = snap(b.uniform(area.y0, area.y1 - 0.4));
          Rect r{px, py, px + 0.4, py + 0.4};
          if (b.place(r, 1.2, area)) {
            b.prism(r, 0, H);
            break;
          }
        }
      }
    }
  }
  s->start_position_W = Vec3(-13, 0, 1);
  s->start_yaw_rad = 0.0;
}

// --------------------------------------------------------------------------------------- outdoor
void buildOutdoor(const SceneOptions& o, Scene* s) {
  Builder b(s, o.seed);
  const double X0 = -10, X1 = 10, Y0 = -15, Y1 = 15, H = 3.0;
  b.frame(makeBox(X0, Y0, 0, X1, Y1, H), o, false);
  s->start_position_W = Vec3(0, -13, 1);
  s->start_yaw_rad = M_PI / 2;
  constexpr double kSpacing = 1.2;  // free gap between footprints: the flight network
  const Rect area = Rect{X0, Y0, X1, Y1}.grown(-kSpacing);
  b.keepOut({-3, -16, 3, -10});  // start zone: 3 m around the start, and behind it
  // Rows of 0.4 m square columns.
  for (int row = 0, tries = 0; row < 2 && tries < 200; ++tries) {
    const bool along_x = b.coin(0.5);
    const int n = b.uniformInt(4, 6);
    const double pitch = snap(b.uniform(2.0, 3.0));
    const double len = (n - 1) * pitch + 0.4;
    const double x = snap(b.uniform(area.x0, area.x1 - (along_x ? len : 0.4)));
    const double y = snap(b.uniform(area.y0, area.y1 - (along_x ? 0.4 : len)));
    const Rect r = along_x ? Rect{x, y, x + len, y + 0.4} : Rect{x, y, x + 0.4, y + len};
    if (!b.place(r, kSpacing, area)) continue;
    for (int k = 0; k < n; ++k) {
      const double px = along_x ? x + k * pitch : x, py = along_x ? y : y + k * pitch;
      b.prism({px, py, px + 0.4, py + 0.4}, 0, H);
    }
    ++row;
  }
  // Parked cars 4.5 x 1.8 x 1.5 m.
  for (int car = 0, tries = 0; car < 5 && tries < 200; ++tries) {
    const bool along_x = b.coin(0.5);
    const double lx = along_x ? 4.5 : 1.8, ly = along_x ? 1.8 : 4.5;
    const double x = snap(b.uniform(area.x0, area.x1 - lx)), y = snap(b.uniform(area.y0, area.y1 - ly));
    const Rect r{x, y, x + lx, y + ly};
    if (!b.place(r, kSpacing, area)) continue;
    b.prism(r, 0, 1.5);
    ++car;
  }
  // Fences: 0.2 m thick, 1.2 m high, segments with 1.4 m gaps.
  for (int fence = 0, tries = 0; fence < 3 && tries < 200; ++tries) {
    const bool along_x = b.coin(0.5);
    const double len = snap(b.uniform(4.0, 8.0));
    const double x = snap(b.uniform(area.x0, area.x1 - (along_x ? len : 0.2)));
    const double y = snap(b.uniform(area.y0, area.y1 - (along_x ? 0.2 : len)));
    const Rect r = along_x ? Rect{x, y, x + len, y + 0.2} : Rect{x, y, x + 0.2, y + len};
    if (!b.place(r, kSpacing, area)) continue;
    for (double t = 0; t < len - 1e-9;) {
      const double seg = std::min(len - t, snap(b.uniform(1.5, 3.0)));
      if (along_x) b.box(x + t, y, 0, x + t + seg, y + 0.2, 1.2);
      else b.box(x, y + t, 0, x + 0.2, y + t + seg, 1.2);
      t += seg + 1.4;
    }
    ++fence;
  }
  // Trees: trunk cylinder r 0.15-0.3 m, canopy of two blobs whose bottom is above 1.9 m.
  for (int tree = 0, tries = 0; tree < 14 && tries < 400; ++tries) {
    const double r = b.uniform(0.15, 0.3);
    const double x = snap(b.uniform(area.x0 + r, area.x1 - r)), y = snap(b.uniform(area.y0 + r, area.y1 - r));
    if (!b.place({x - r, y - r, x + r, y + r}, kSpacing, area)) continue;
    b.tree(x, y, r, 0.7, 1.2, 1.9, 0.3);
    ++tree;
  }
}

// ------------------------------------------------------------------------------------------ maze
void buildMaze(const SceneOptions& o, Scene* s) {
  Builder b(s, o.seed);
  const double H = 2.0;
  b.frame(makeBox(-4, -4, 0, 4, 4, H), o, true);
  // South corridor y in [-4, -1.4], middle [-1.2, 1.2], north [1.4, 4]; walls 0.2 m.
  const double door = 1.4;
  const double xa = snap(b.uniform(1.5, 3.2));   // opening south <-> middle, east side
  const double xb = snap(b.uniform(-3.2, -1.5));  // opening middle <-> north, west side
  b.box(-4, -1.4, 0, 4, -1.2, H);
  b.carve(xa - door / 2, -1.41, 0, xa + door / 2, -1.19, H);
  b.box(-4, 1.2, 0, 4, 1.4, H);
  b.carve(xb - door / 2, 1.19, 0, xb + door / 2, 1.41, H);
  // Divider in the north corridor (x in [0.8, 1.0]) with a doorway: two rooms.
  const double yc = snap(b.uniform(2.2, 3.2));
  b.box(0.8, 1.4, 0, 1.0, 4, H);
  b.carve(0.79, yc - door / 2, 0, 1.01, yc + door / 2, H);
  // A desk in the north-east room and a cabinet in the middle corridor against the north wall.
  const double dx = snap(b.uniform(2.0, 2.6));
  b.box(dx, 3.3, 0, dx + 1.4, 4, 0.75);
  const double cx = snap(b.uniform(-0.8, 0.4));
  b.box(cx, 0.7, 0, cx + 1.0, 1.2, 1.8);
  s->start_position_W = Vec3(-2.8, -2.7, 1);
  s->start_yaw_rad = 0.0;
}

}  // namespace

bool buildBuiltinScene(const std::string& name, const SceneOptions& options, Scene* scene) {
  if (name == "office") buildOffice(options, scene);
  else if (name == "outdoor") buildOutdoor(options, scene);
  else if (name == "maze") buildMaze(options, scene);
  else if (name == "city") buildCity(options, scene);
  else return false;
  scene->name = name;
  scene->source = "built-in:" + name + ":" + std::to_string(options.seed);
  return true;
}

}  // namespace faep::sim::internal
