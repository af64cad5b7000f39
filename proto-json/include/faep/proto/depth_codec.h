// Lossless compressed depth frames (faep/1.1): the wire encodings `16UC1+zstd` and `32FC1+zstd`
// are the raw little-endian image bytes of `16UC1` / `32FC1` as one zstd frame (libzstd).
// Decoding writes straight into the DepthImage's buffer (no intermediate copy). Also the bounded
// zstd helpers of recordings.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "faep/sensing/camera.h"

namespace faep::proto {

// A wire encoding: the pixel format and whether the bytes are zstd-compressed.
struct DepthWireEncoding {
  sensing::DepthEncoding pixels = sensing::DepthEncoding::k16UC1;
  bool zstd = false;
};
// "16UC1", "32FC1", "16UC1+zstd", "32FC1+zstd"; false for anything else.
bool parseDepthEncoding(const std::string& name, DepthWireEncoding* out);
std::string depthEncodingName(const DepthWireEncoding& e);
// Every encoding the server accepts (the `frame.depth:<name>` capabilities).
std::vector<std::string> depthEncodingNames();

// Compresses an image's bytes (zstd level `level`, 1 = fastest).
std::string compressDepth(const sensing::DepthImage& image, int level = 1);
// Any bytes as one zstd frame (recordings compress raw attachments with it).
std::string zstdCompress(const std::string& bytes, int level = 1);
// One zstd frame back into *out, which must hold exactly `expect_bytes` (its declared content size):
// a frame that would decompress to more is refused before anything of that size is allocated.
bool zstdDecompressExact(const std::string& z, size_t expect_bytes, std::string* out, std::string* why);

// Decodes `size` bytes of wire data into *image (width, height and pixel format already set, data
// sized to width x height x bytes per pixel). False with a message naming what was wrong (not a
// zstd frame, decompressed size not width x height x bytes per pixel).
bool decodeDepth(const uint8_t* data, size_t size, const DepthWireEncoding& encoding, sensing::DepthImage* image,
                 std::string* why);

}  // namespace faep::proto
