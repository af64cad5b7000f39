// Depth frame wire encodings (raw and zstd); see depth_codec.h.
#include "faep/proto/depth_codec.h"

#include <zstd.h>

#include <cstring>

namespace faep::proto {

bool parseDepthEncoding(const std::string& name, DepthWireEncoding* out) {
  const std::string suffix = "+zstd";
  std::string base = name;
  out->zstd = false;
  if (base.size() > suffix.size() && base.compare(base.size() - suffix.size(), suffix.size(), suffix) == 0) {
    out->zstd = true;
    base.resize(base.size() - suffix.size());
  }
  if (base == "16UC1") out->pixels = sensing::DepthEncoding::k16UC1;
  else if (base == "32FC1") out->pixels = sensing::DepthEncoding::k32FC1;
  else return false;
  return true;
}

std::string depthEncodingName(const DepthWireEncoding& e) {
  return std::string(e.pixels == sensing::DepthEncoding::k16UC1 ? "16UC1" : "32FC1") + (e.zstd ? "+zstd" : "");
}

std::vector<std::string> depthEncodingNames() { return {"16UC1", "32FC1", "16UC1+zstd", "32FC1+zstd"}; }

std::string compressDepth(const sensing::DepthImage& image, int level) {
  std::string out(ZSTD_compressBound(image.data.size()), '\0');
  const size_t n = ZSTD_compress(out.data(), out.size(), image.data.data(), image.data.size(), level);
  if (ZSTD_isError(n)) return {};
  out.resize(n);
  return out;
}

std::string zstdCompress(const std::string& bytes, int level) {
  std::string out(ZSTD_compressBound(bytes.size()), '\0');
  const size_t n = ZSTD_compress(out.data(), out.size(), bytes.data(), bytes.size(), level);
  if (ZSTD_isError(n)) return {};
  out.resize(n);
  return out;
}

bool zstdDecompressExact(const std::string& z, size_t expect_bytes, std::string* out, std::string* why) {
  const unsigned long long content = ZSTD_getFrameContentSize(z.data(), z.size());
  if (content == ZSTD_CONTENTSIZE_ERROR) {
    if (why) *why = "not a zstd frame";
    return false;
  }
  if (content != ZSTD_CONTENTSIZE_UNKNOWN && content != expect_bytes) {
    if (why) *why = "zstd frame holds " + std::to_string(content) + " bytes, expected " + std::to_string(expect_bytes);
    return false;
  }
  out->assign(expect_bytes, '\0');  // the declared size; a longer frame fails on this bound
  const size_t n = ZSTD_decompress(out->data(), expect_bytes, z.data(), z.size());
  if (ZSTD_isError(n) || n != expect_bytes) {
    if (why) *why = ZSTD_isError(n) ? std::string("zstd: ") + ZSTD_getErrorName(n)
                                    : "zstd frame holds " + std::to_string(n) + " bytes, expected " + std::to_string(expect_bytes);
    return false;
  }
  return true;
}

bool decodeDepth(const uint8_t* data, size_t size, const DepthWireEncoding& encoding, sensing::DepthImage* image,
                 std::string* why) {
  const size_t want = static_cast<size_t>(image->width_px) * image->height_px * image->bytesPerPixel();
  image->data.resize(want);
  if (!encoding.zstd) {
    if (size != want) {
      if (why) *why = "data is " + std::to_string(size) + " bytes, expected width x height x " +
                      std::to_string(image->bytesPerPixel()) + " = " + std::to_string(want);
      return false;
    }
    std::memcpy(image->data.data(), data, size);
    return true;
  }
  const unsigned long long content = ZSTD_getFrameContentSize(data, size);
  if (content == ZSTD_CONTENTSIZE_ERROR) {
    if (why) *why = "data is not a zstd frame";
    return false;
  }
  if (content != ZSTD_CONTENTSIZE_UNKNOWN && content != want) {
    if (why) *why = "zstd frame holds " + std::to_string(content) + " bytes, expected width x height x " +
                    std::to_string(image->bytesPerPixel()) + " = " + std::to_string(want);
    return false;
  }
  // Straight into the image buffer: no intermediate copy.
  const size_t n = ZSTD_decompress(image->data.data(), want, data, size);
  if (ZSTD_isError(n) || n != want) {
    if (why) *why = ZSTD_isError(n) ? std::string("zstd: ") + ZSTD_getErrorName(n)
                                    : "zstd frame holds " + std::to_string(n) + " bytes, expected " + std::to_string(want);
    return false;
  }
  return true;
}

}  // namespace faep::proto
