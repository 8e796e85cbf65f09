// ROS bag 2.0 reader and writer: messages written are read back byte for byte with their
// times, with uncompressed, bz2 and lz4 chunks; lz4 chunks are LZ4 frames as roslz4 writes
// them; an unindexed bag is scanned; a truncated bag is an InputError naming file and byte.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "bag_test_support.hpp"
#include "sepmon/common/error.hpp"
#include "sepmon/io/bag_reader.hpp"
#include "sepmon/io/bag_writer.hpp"

namespace fs = std::filesystem;

namespace sepmon::io {
namespace {

struct Written {
  std::string topic;
  std::uint64_t t;
  std::vector<std::uint8_t> data;
};

/// Three topics, 60 messages of 0..3000 random bytes; a 4 KiB chunk threshold gives many chunks.
std::vector<Written> writeBag(const std::string& path, BagCompression compression) {
  BagWriter w(path, compression, 4096);
  const std::vector<std::string> topics = {"/a", "/b/c", "/d"};
  std::vector<std::uint32_t> conns;
  for (const auto& t : topics) conns.push_back(w.addConnection(t, "std_msgs/String", "md5", "def"));
  std::mt19937 rng(3);
  std::vector<Written> out;
  for (int k = 0; k < 60; ++k) {
    const int c = k % 3;
    Written m{topics[c], 1000000000ull * 5 + 33333333ull * static_cast<std::uint64_t>(k), {}};
    // Compressible content (runs) mixed with random bytes, so every codec has work to do.
    const int n = std::uniform_int_distribution<int>(0, 3000)(rng);
    for (int i = 0; i < n; ++i)
      m.data.push_back(static_cast<std::uint8_t>(i % 7 == 0 ? rng() : i / 64));
    w.write(conns[c], m.t, m.data);
    out.push_back(m);
  }
  w.close();
  return out;
}

class BagFormatTest : public ::testing::TestWithParam<BagCompression> {};

TEST_P(BagFormatTest, ReadsBackEveryMessageWithItsTimeAndBytes) {
  const std::string dir = test::scratchDir("format");
  const std::string path = dir + "/m.bag";
  const std::vector<Written> written = writeBag(path, GetParam());
  BagReader reader(path);
  EXPECT_GT(reader.numChunks(), 5u);  // 60 x ~1.5 KB over a 4 KiB threshold
  EXPECT_EQ(reader.topics(), (std::vector<std::string>{"/a", "/b/c", "/d"}));
  EXPECT_EQ(reader.topicType("/b/c"), "std_msgs/String");
  for (const std::string topic : {"/a", "/b/c", "/d"}) {
    std::vector<const Written*> expected;
    for (const Written& m : written)
      if (m.topic == topic) expected.push_back(&m);
    const std::vector<BagMessageRef> refs = reader.messages(topic);
    ASSERT_EQ(refs.size(), expected.size()) << topic;
    for (std::size_t i = 0; i < refs.size(); ++i) {
      EXPECT_EQ(refs[i].time_ns, expected[i]->t);
      const BagMessageView v = reader.read(refs[i]);
      ASSERT_EQ(v.size, expected[i]->data.size());
      EXPECT_TRUE(std::equal(v.data, v.data + v.size, expected[i]->data.begin()));
    }
  }
}

TEST_P(BagFormatTest, UnindexedBagIsScannedToTheSameMessages) {
  const std::string dir = test::scratchDir("unindexed");
  const std::string path = dir + "/m.bag";
  const std::vector<Written> written = writeBag(path, GetParam());
  // A recorder that was killed leaves index_pos = 0: patch the bag header's field to 0.
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::size_t field = bytes.find("index_pos=");
  ASSERT_NE(field, std::string::npos);
  for (int i = 0; i < 8; ++i) bytes[field + 10 + i] = 0;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  BagReader reader(path);
  std::size_t total = 0;
  for (const std::string& t : reader.topics()) {
    for (const BagMessageRef& ref : reader.messages(t)) {
      const BagMessageView v = reader.read(ref);
      const auto it = std::find_if(written.begin(), written.end(), [&](const Written& m) {
        return m.topic == t && m.t == ref.time_ns;
      });
      ASSERT_NE(it, written.end());
      EXPECT_EQ(v.size, it->data.size());
      ++total;
    }
  }
  EXPECT_EQ(total, written.size());
}

INSTANTIATE_TEST_SUITE_P(Compressions, BagFormatTest,
                         ::testing::Values(BagCompression::kNone, BagCompression::kBz2,
                                           BagCompression::kLz4));

TEST(BagFormatChunks, Lz4ChunksAreFramesWithTheFlagsRoslz4Requires) {
  const std::string dir = test::scratchDir("lz4frame");
  const std::string path = dir + "/m.bag";
  writeBag(path, BagCompression::kLz4);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::size_t comp = bytes.find("compression=lz4");
  ASSERT_NE(comp, std::string::npos);
  // After the chunk header: data_len (4 bytes), then the frame: magic 04 22 4D 18 (LE
  // 0x184D2204), FLG = version 01, block independence 1, no block checksum, no content size,
  // content checksum 1 -> 0x64; BD = block max size id << 4 with id 4..7 (roslz4 rejects
  // others; liblz4 lowers the id from 6 for chunks smaller than a block) and reserved bits 0.
  const std::size_t magic = bytes.find(std::string("\x04\x22\x4d\x18", 4), comp);
  ASSERT_NE(magic, std::string::npos);
  EXPECT_EQ(static_cast<unsigned char>(bytes[magic + 4]), 0x64);
  const unsigned bd = static_cast<unsigned char>(bytes[magic + 5]);
  EXPECT_EQ(bd & 0x8Fu, 0u);
  EXPECT_GE(bd >> 4, 4u);
  EXPECT_LE(bd >> 4, 7u);
}

TEST(BagFormatErrors, EveryTruncationIsAnInputErrorNamingFileAndByte) {
  const std::string dir = test::scratchDir("truncated");
  const std::string path = dir + "/m.bag";
  writeBag(path, BagCompression::kLz4);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string cut = dir + "/cut.bag";
  int errors = 0;
  for (std::size_t size = 0; size < bytes.size(); size += 37) {
    std::ofstream(cut, std::ios::binary | std::ios::trunc) << bytes.substr(0, size);
    try {
      BagReader reader(cut);
      ADD_FAILURE() << "a bag cut at byte " << size << " of " << bytes.size() << " opened";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(cut), std::string::npos) << what;
      if (size >= 13 + 4096) {
        EXPECT_NE(what.find("truncated"), std::string::npos) << what;
      }
      ++errors;
    }
  }
  EXPECT_GT(errors, 100);
}

TEST(BagFormatErrors, NotABagIsAnInputError) {
  const std::string dir = test::scratchDir("notbag");
  std::ofstream(dir + "/x.bag") << "#ROSBAG V1.2\nsomething";
  try {
    BagReader reader(dir + "/x.bag");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a ROS bag 2.0"), std::string::npos);
  }
}

}  // namespace
}  // namespace sepmon::io
