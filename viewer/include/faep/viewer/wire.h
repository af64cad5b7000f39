// The viewer's binary WebSocket messages (viewer/README.md, "Wire format"): sorted voxel indices
// as LEB128 varints of their differences, so a wall column of occupied voxels costs a byte each.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace faep::viewer {

// First byte of a binary message.
enum class BinaryKind : uint8_t { kVoxels = 1, kFrontiers = 2 };

// Appends v as an unsigned LEB128 varint (7 bits a byte, low bits first).
void putVarint(uint64_t v, std::string* out);
// Reads a varint at *pos; false when the input ends inside it.
bool getVarint(const std::string& in, size_t* pos, uint64_t* v);
// Appends the count, then the differences of the sorted indices (the first from 0).
void putSortedIndices(std::vector<uint32_t> indices, std::string* out);
bool getSortedIndices(const std::string& in, size_t* pos, std::vector<uint32_t>* out);

// Voxel delta: [kind][flags: 1 = reset (the set replaces the page's)][added][removed].
std::string encodeVoxelDelta(const std::vector<uint32_t>& added, const std::vector<uint32_t>& removed, bool reset);
bool decodeVoxelDelta(const std::string& msg, std::vector<uint32_t>* added, std::vector<uint32_t>* removed,
                      bool* reset);

// Frontier clusters (a full replacement): [kind][count] then per cluster [uid][active 0/1][cells].
struct ClusterCells {
  uint64_t uid = 0;
  bool active = true;
  std::vector<uint32_t> cells;  // linear voxel indices
};
std::string encodeFrontiers(const std::vector<ClusterCells>& clusters);
bool decodeFrontiers(const std::string& msg, std::vector<ClusterCells>* clusters);

}  // namespace faep::viewer
