// The built-in `city` scene (120 x 120 x 10 m): a street grid of 5 x 5 blocks, solid buildings,
// hollow one-storey buildings with doors, parks with trees, a perimeter wall; deterministic by seed.
#include "scene_builder.h"

namespace faep::sim::internal {

namespace {

constexpr double kHalf = 60.0;      // box [-60, 60]^2 x [0, 10]
constexpr double kHeight = 10.0;
constexpr int kBlocks = 5;          // blocks per side
constexpr double kStreet = 5.0;     // street width, also along the perimeter
constexpr double kCityWall = 0.3;   // perimeter and hollow-building walls (m)

// A hollow building on footprint r: walls, a roof slab, 1-3 doors (>= 2 m wide, 2.4 m high) onto
// the streets, a partition with a 2 m doorway and a few pillars.
void hollowBuilding(Builder& b, const Rect& r) {
  const double h = snap(b.uniform(3.5, 5.0));
  const double t = kCityWall;
  b.box(r.x0, r.y0, 0, r.x1, r.y0 + t, h);  // south
  b.box(r.x0, r.y1 - t, 0, r.x1, r.y1, h);  // north
  b.box(r.x0, r.y0, 0, r.x0 + t, r.y1, h);  // west
  b.box(r.x1 - t, r.y0, 0, r.x1, r.y1, h);  // east
  b.box(r.x0, r.y0, h, r.x1, r.y1, h + t);  // roof
  const double xm = snap(0.5 * (r.x0 + r.x1));  // the partition, x in [xm, xm + 0.2]
  const int doors = b.uniformInt(1, 3);
  const int first_side = b.uniformInt(0, 3);
  for (int d = 0; d < doors; ++d) {
    const int side = (first_side + d) % 4;  // 0 south, 1 east, 2 north, 3 west
    const double w = snap(b.uniform(2.0, 2.6));
    const bool along_x = side == 0 || side == 2;
    double lo = (along_x ? r.x0 : r.y0) + 1.0 + w / 2, hi = (along_x ? r.x1 : r.y1) - 1.0 - w / 2;
    // South and north doors keep clear of the partition at xm (one half of the wall or the other).
    if (along_x && b.coin(0.5)) hi = xm - 0.6 - w / 2;
    else if (along_x) lo = xm + 0.8 + w / 2;
    const double c = snap(b.uniform(lo, hi));
    if (side == 0) b.carve(c - w / 2, r.y0 - 0.01, 0, c + w / 2, r.y0 + t + 0.01, 2.4);
    if (side == 2) b.carve(c - w / 2, r.y1 - t - 0.01, 0, c + w / 2, r.y1 + 0.01, 2.4);
    if (side == 3) b.carve(r.x0 - 0.01, c - w / 2, 0, r.x0 + t + 0.01, c + w / 2, 2.4);
    if (side == 1) b.carve(r.x1 - t - 0.01, c - w / 2, 0, r.x1 + 0.01, c + w / 2, 2.4);
  }
  // Partition across the middle with a 2 m doorway.
  b.box(xm, r.y0, 0, xm + 0.2, r.y1, h);
  const double yc = snap(b.uniform(r.y0 + 2.5, r.y1 - 2.5));
  b.carve(xm - 0.01, yc - 1.0, 0, xm + 0.21, yc + 1.0, 2.4);
  // Pillars, 0.4 m, in the middle of each half.
  for (const double px : {snap(0.5 * (r.x0 + xm)), snap(0.5 * (xm + r.x1))})
    if (b.coin(0.6)) {
      const double py = snap(b.uniform(r.y0 + 3.0, r.y1 - 3.4));
      b.box(px, py, 0, px + 0.4, py + 0.4, h);
    }
}

// Solid buildings: one or two towers on the block (4-12 m; above the box top they close it).
void solidBuildings(Builder& b, const Rect& r) {
  if (b.coin(0.5)) {
    b.prism(r, 0, snap(b.uniform(4.0, 12.0)));
    return;
  }
  const bool split_x = b.coin(0.5);
  const double gap = 3.0;  // an alley the vehicle fits through
  const double mid = snap(split_x ? 0.5 * (r.x0 + r.x1) : 0.5 * (r.y0 + r.y1));
  const Rect a = split_x ? Rect{r.x0, r.y0, mid - gap / 2, r.y1} : Rect{r.x0, r.y0, r.x1, mid - gap / 2};
  const Rect c = split_x ? Rect{mid + gap / 2, r.y0, r.x1, r.y1} : Rect{r.x0, mid + gap / 2, r.x1, r.y1};
  b.prism(a, 0, snap(b.uniform(4.0, 12.0)));
  b.prism(c, 0, snap(b.uniform(4.0, 12.0)));
}

// A park: trees (trunk and a two-blob canopy above 2 m) and low benches, 1.5 m apart.
void park(Builder& b, const Rect& r) {
  b.clearPlacements();
  const int trees = b.uniformInt(4, 8);
  for (int n = 0, tries = 0; n < trees && tries < 200; ++tries) {
    const double tr = b.uniform(0.15, 0.3);
    const double x = snap(b.uniform(r.x0 + 1.5, r.x1 - 1.5)), y = snap(b.uniform(r.y0 + 1.5, r.y1 - 1.5));
    if (!b.place({x - 1.3, y - 1.3, x + 1.3, y + 1.3}, 1.5, r)) continue;
    b.tree(x, y, tr, 0.8, 1.3, 2.0, 1.5);
    ++n;
  }
  for (int n = 0, tries = 0; n < 3 && tries < 50; ++tries) {
    const double x = snap(b.uniform(r.x0 + 1.0, r.x1 - 2.5)), y = snap(b.uniform(r.y0 + 1.0, r.y1 - 1.5));
    const Rect bench{x, y, x + 1.5, y + 0.5};
    if (!b.place(bench, 1.5, r)) continue;
    b.prism(bench, 0, 0.5);
    ++n;
  }
}

}  // namespace

void buildCity(const SceneOptions& o, Scene* s) {
  Builder b(s, o.seed);
  b.frame(makeBox(-kHalf, -kHalf, 0, kHalf, kHalf, kHeight), o, false);
  // Perimeter wall just outside the box, above its top.
  const double t = kCityWall, top = kHeight + kSlab, L = kHalf;
  b.box(-L - t, -L - t, 0, L + t, -L, top);
  b.box(-L - t, L, 0, L + t, L + t, top);
  b.box(-L - t, -L, 0, -L, L, top);
  b.box(L, -L, 0, L + t, L, top);
  const double block = (2 * kHalf - (kBlocks + 1) * kStreet) / kBlocks;  // 18 m
  for (int i = 0; i < kBlocks; ++i)
    for (int j = 0; j < kBlocks; ++j) {
      const double x0 = -kHalf + kStreet + i * (block + kStreet), y0 = -kHalf + kStreet + j * (block + kStreet);
      const Rect lot{x0, y0, x0 + block, y0 + block};
      const double kind = b.uniform(0.0, 1.0);
      const double setback = snap(b.uniform(0.5, 2.0));
      const Rect foot = lot.grown(-setback);
      if (kind < 0.4) solidBuildings(b, foot);
      else if (kind < 0.75) hollowBuilding(b, foot);
      else park(b, lot);
    }
  // Start: the south-west street crossing, nothing within 1 m.
  s->start_position_W = Vec3(-kHalf + kStreet / 2, -kHalf + kStreet / 2, 1.5);
  s->start_yaw_rad = M_PI / 4;
}

}  // namespace faep::sim::internal
