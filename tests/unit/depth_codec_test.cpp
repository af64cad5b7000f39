// Depth wire encodings (faep/1.1): names, lossless zstd round trips, clear errors, and the
// extremes (empty, truncated, zstd bombs refused without allocating their size).
#include "faep/proto/depth_codec.h"

#include <gtest/gtest.h>
#include <zstd.h>

using namespace faep;

TEST(DepthCodec, NamesRoundTrip) {
  for (const std::string& n : proto::depthEncodingNames()) {
    proto::DepthWireEncoding e;
    ASSERT_TRUE(proto::parseDepthEncoding(n, &e)) << n;
    EXPECT_EQ(proto::depthEncodingName(e), n);
  }
  proto::DepthWireEncoding e;
  EXPECT_FALSE(proto::parseDepthEncoding("16UC1+lz4", &e));
  EXPECT_FALSE(proto::parseDepthEncoding("+zstd", &e));
}

TEST(DepthCodec, ZstdIsLosslessAndSmallOnASparseFrame) {
  // A 640 x 480 16UC1 frame rendered at pixel_skip 2 (one pixel in four set, the rest 0).
  sensing::DepthImage img = sensing::DepthImage::Make(640, 480, sensing::DepthEncoding::k16UC1);
  for (int v = 0; v < 480; v += 2)
    for (int u = 0; u < 640; u += 2) img.setDepthM(u, v, 1.0f + 0.001f * ((u * 7 + v * 3) % 900));
  const std::string packed = proto::compressDepth(img);
  ASSERT_FALSE(packed.empty());
  EXPECT_LT(packed.size(), img.data.size() / 4);
  sensing::DepthImage back = sensing::DepthImage::Make(640, 480, sensing::DepthEncoding::k16UC1);
  std::string why;
  proto::DepthWireEncoding e;
  ASSERT_TRUE(proto::parseDepthEncoding("16UC1+zstd", &e));
  ASSERT_TRUE(proto::decodeDepth(reinterpret_cast<const uint8_t*>(packed.data()), packed.size(), e, &back, &why)) << why;
  EXPECT_EQ(back.data, img.data);
}

TEST(DepthCodec, ErrorsSayWhatWasWrong) {
  sensing::DepthImage small = sensing::DepthImage::Make(4, 2, sensing::DepthEncoding::k16UC1);
  sensing::DepthImage target = sensing::DepthImage::Make(8, 2, sensing::DepthEncoding::k16UC1);
  const std::string packed = proto::compressDepth(small);  // 16 bytes, the target needs 32
  proto::DepthWireEncoding e;
  proto::parseDepthEncoding("16UC1+zstd", &e);
  std::string why;
  EXPECT_FALSE(proto::decodeDepth(reinterpret_cast<const uint8_t*>(packed.data()), packed.size(), e, &target, &why));
  EXPECT_NE(why.find("holds 16 bytes, expected width x height x 2 = 32"), std::string::npos) << why;
  const std::string junk = "not zstd at all";
  EXPECT_FALSE(proto::decodeDepth(reinterpret_cast<const uint8_t*>(junk.data()), junk.size(), e, &target, &why));
  EXPECT_NE(why.find("not a zstd frame"), std::string::npos) << why;
  proto::parseDepthEncoding("16UC1", &e);
  EXPECT_FALSE(proto::decodeDepth(reinterpret_cast<const uint8_t*>(junk.data()), junk.size(), e, &target, &why));
  EXPECT_NE(why.find("data is 15 bytes, expected width x height x 2 = 32"), std::string::npos) << why;
}

// A zstd frame without a declared content size (as a streaming encoder writes it).
static std::string zstdWithoutContentSize(const std::string& bytes) {
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_contentSizeFlag, 0);
  std::string out(ZSTD_compressBound(bytes.size()), '\0');
  const size_t n = ZSTD_compress2(cctx, out.data(), out.size(), bytes.data(), bytes.size());
  ZSTD_freeCCtx(cctx);
  out.resize(ZSTD_isError(n) ? 0 : n);
  return out;
}

TEST(DepthCodec, ExtremesAreRefused) {
  proto::DepthWireEncoding e;
  proto::parseDepthEncoding("16UC1+zstd", &e);
  sensing::DepthImage img = sensing::DepthImage::Make(64, 48, sensing::DepthEncoding::k16UC1);
  for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = static_cast<uint8_t>(i * 31);
  std::string why;
  sensing::DepthImage target = sensing::DepthImage::Make(64, 48, sensing::DepthEncoding::k16UC1);
  // Empty payload.
  EXPECT_FALSE(proto::decodeDepth(nullptr, 0, e, &target, &why));
  EXPECT_NE(why.find("not a zstd frame"), std::string::npos) << why;
  // Truncated frame: the header is intact, the blocks are cut.
  const std::string packed = proto::compressDepth(img);
  const std::string cut = packed.substr(0, packed.size() / 2);
  EXPECT_FALSE(proto::decodeDepth(reinterpret_cast<const uint8_t*>(cut.data()), cut.size(), e, &target, &why));
  EXPECT_NE(why.find("zstd"), std::string::npos) << why;
  // A bomb: 64 MiB of zeros in a few kB; declared size refused from the header alone.
  const std::string zeros(64u << 20, '\0');
  const std::string bomb = proto::zstdCompress(zeros);
  ASSERT_LT(bomb.size(), 10000u);
  EXPECT_FALSE(proto::decodeDepth(reinterpret_cast<const uint8_t*>(bomb.data()), bomb.size(), e, &target, &why));
  EXPECT_NE(why.find("holds 67108864 bytes, expected width x height x 2 = 6144"), std::string::npos) << why;
  EXPECT_EQ(target.data.size(), 6144u);  // never grown to the bomb's size
  // The same bomb without a declared size: decoding stops at the frame's size.
  const std::string silent = zstdWithoutContentSize(zeros);
  ASSERT_FALSE(silent.empty());
  EXPECT_FALSE(proto::decodeDepth(reinterpret_cast<const uint8_t*>(silent.data()), silent.size(), e, &target, &why));
  EXPECT_NE(why.find("zstd: "), std::string::npos) << why;
  EXPECT_EQ(target.data.size(), 6144u);
}

TEST(DepthCodec, ExactDecompressionForRecordings) {
  const std::string bytes = "faep recording attachment, faep recording attachment";
  const std::string z = proto::zstdCompress(bytes);
  std::string out, why;
  ASSERT_TRUE(proto::zstdDecompressExact(z, bytes.size(), &out, &why)) << why;
  EXPECT_EQ(out, bytes);
  EXPECT_FALSE(proto::zstdDecompressExact(z, bytes.size() - 1, &out, &why));
  EXPECT_NE(why.find("holds 52 bytes, expected 51"), std::string::npos) << why;
  EXPECT_FALSE(proto::zstdDecompressExact("", 10, &out, &why));
  EXPECT_NE(why.find("not a zstd frame"), std::string::npos) << why;
  const std::string silent = zstdWithoutContentSize(std::string(1u << 20, 'x'));
  EXPECT_FALSE(proto::zstdDecompressExact(silent, 1000, &out, &why));
  EXPECT_EQ(out.size(), 1000u);  // the bound, not the megabyte the frame holds
}
