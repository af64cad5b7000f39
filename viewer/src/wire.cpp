// Varint and delta coding of the viewer's binary messages.
#include "faep/viewer/wire.h"

#include <algorithm>

namespace faep::viewer {

void putVarint(uint64_t v, std::string* out) {
  while (v >= 0x80) {
    out->push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<char>(v));
}

bool getVarint(const std::string& in, size_t* pos, uint64_t* v) {
  *v = 0;
  for (int shift = 0; shift < 64 && *pos < in.size(); shift += 7) {
    const auto b = static_cast<uint8_t>(in[(*pos)++]);
    *v |= static_cast<uint64_t>(b & 0x7f) << shift;
    if ((b & 0x80) == 0) return true;
  }
  return false;
}

void putSortedIndices(std::vector<uint32_t> indices, std::string* out) {
  std::sort(indices.begin(), indices.end());
  putVarint(indices.size(), out);
  uint32_t prev = 0;
  for (const uint32_t i : indices) {
    putVarint(i - prev, out);
    prev = i;
  }
}

bool getSortedIndices(const std::string& in, size_t* pos, std::vector<uint32_t>* out) {
  uint64_t n = 0;
  if (!getVarint(in, pos, &n) || n > in.size()) return false;  // every index takes >= 1 byte
  out->clear();
  out->reserve(n);
  uint64_t prev = 0;
  for (uint64_t k = 0; k < n; ++k) {
    uint64_t d = 0;
    if (!getVarint(in, pos, &d)) return false;
    prev += d;
    if (prev > UINT32_MAX) return false;
    out->push_back(static_cast<uint32_t>(prev));
  }
  return true;
}

std::string encodeVoxelDelta(const std::vector<uint32_t>& added, const std::vector<uint32_t>& removed, bool reset) {
  std::string out;
  out.reserve(8 + added.size() + removed.size());
  out.push_back(static_cast<char>(BinaryKind::kVoxels));
  out.push_back(static_cast<char>(reset ? 1 : 0));
  putSortedIndices(added, &out);
  putSortedIndices(removed, &out);
  return out;
}

bool decodeVoxelDelta(const std::string& msg, std::vector<uint32_t>* added, std::vector<uint32_t>* removed,
                      bool* reset) {
  if (msg.size() < 2 || static_cast<uint8_t>(msg[0]) != static_cast<uint8_t>(BinaryKind::kVoxels)) return false;
  *reset = (msg[1] & 1) != 0;
  size_t pos = 2;
  return getSortedIndices(msg, &pos, added) && getSortedIndices(msg, &pos, removed) && pos == msg.size();
}

std::string encodeFrontiers(const std::vector<ClusterCells>& clusters) {
  std::string out;
  out.push_back(static_cast<char>(BinaryKind::kFrontiers));
  putVarint(clusters.size(), &out);
  for (const ClusterCells& c : clusters) {
    putVarint(c.uid, &out);
    out.push_back(static_cast<char>(c.active ? 1 : 0));
    putSortedIndices(c.cells, &out);
  }
  return out;
}

bool decodeFrontiers(const std::string& msg, std::vector<ClusterCells>* clusters) {
  if (msg.empty() || static_cast<uint8_t>(msg[0]) != static_cast<uint8_t>(BinaryKind::kFrontiers)) return false;
  size_t pos = 1;
  uint64_t n = 0;
  if (!getVarint(msg, &pos, &n) || n > msg.size()) return false;
  clusters->assign(n, {});
  for (ClusterCells& c : *clusters) {
    if (!getVarint(msg, &pos, &c.uid) || pos >= msg.size()) return false;
    c.active = msg[pos++] != 0;
    if (!getSortedIndices(msg, &pos, &c.cells)) return false;
  }
  return pos == msg.size();
}

}  // namespace faep::viewer
