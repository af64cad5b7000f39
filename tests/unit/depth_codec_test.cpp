// Depth wire encodings (faep/1.1): names, lossless zstd round trips, and clear errors.
#include "faep/proto/depth_codec.h"

#include <gtest/gtest.h>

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
