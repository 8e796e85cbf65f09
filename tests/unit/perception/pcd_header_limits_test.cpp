// PCD headers that promise more than the file holds (found while fuzzing the reader, issue 9):
// each is an InputError naming the file and the field, raised before PCL allocates what the
// header claims (a 100-byte file could otherwise ask for 4 GB), and WIDTH x HEIGHT may not
// overflow.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "sepmon/common/error.hpp"
#include "sepmon/perception/pcd_reader.hpp"

namespace sepmon::perception {
namespace {

namespace fs = std::filesystem;

std::string header(const std::string& width, const std::string& height, const std::string& points,
                   const std::string& data) {
  return "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + width +
         "\nHEIGHT " + height + "\nPOINTS " + points + "\nDATA " + data + "\n";
}

class PcdHeaderLimitsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("sepmon_pcd_limits_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& bytes) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }
  // readPcd(path) throws an InputError naming the file and `field`.
  void expectError(const std::string& path, const std::string& field) {
    try {
      readPcd(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.field(), field) << e.what();
    }
  }
  fs::path dir_;
};

TEST_F(PcdHeaderLimitsTest, WidthTimesHeightMayNotOverflow) {
  // 3037000500² > 2^63: the product overflowed a long (UBSan: signed overflow).
  expectError(write("overflow.pcd", header("3037000500", "3037000500", "1", "ascii")), "POINTS");
  expectError(write("wide.pcd", header("4294967296", "1", "4294967296", "ascii")), "WIDTH");
  expectError(write("tall.pcd", header("1", "99999999999", "99999999999", "ascii")), "HEIGHT");
}

TEST_F(PcdHeaderLimitsTest, MorePointsThanTheFileHoldsAreRefusedBeforeReading) {
  expectError(write("ascii.pcd", header("1000000000", "1", "1000000000", "ascii") + "0 0 0\n"),
              "DATA");
  expectError(write("binary.pcd", header("1000", "1", "1000", "binary") + std::string(12, '\0')),
              "DATA");
}

TEST_F(PcdHeaderLimitsTest, MalformedHeaderLinesAreRefusedBeforePclReadsThem) {
  // PCL 1.13's reader dereferenced null on a header holding NUL and control bytes (fuzzing,
  // tests/fuzz/corpus/pcd/regression_nul_in_header.pcd).
  std::string nul = header("1", "1", "1", "ascii") + "0 0 1\n";
  nul.insert(11, std::string("\x01\0\0\0LDS", 8));
  expectError(write("nul.pcd", nul), "header");
  std::string field = header("1", "1", "1", "ascii") + "0 0 1\n";
  field.replace(field.find("FIELDS x y z"), 12, "FIELDS x \x06 z");
  expectError(write("control.pcd", field), "header");
  std::string latin = header("1", "1", "1", "ascii") + "0 0 1\n";
  latin.replace(latin.find("FIELDS x y z"), 12, "FIELDS x \xe9 z");
  expectError(write("latin.pcd", latin), "header");
  // One SIZE and TYPE entry per field (PCL indexes them per field unchecked).
  std::string no_size = header("1", "1", "1", "ascii") + "0 0 1\n";
  no_size.erase(no_size.find("SIZE 4 4 4\n"), 11);
  expectError(write("no_size.pcd", no_size), "SIZE");
  std::string short_type = header("1", "1", "1", "ascii") + "0 0 1\n";
  short_type.replace(short_type.find("TYPE F F F"), 10, "TYPE F F");
  expectError(write("short_type.pcd", short_type), "TYPE");
  // TYPE is F, I or U: PCL 1.13 threw std::out_of_range from its header parser on a TYPE of
  // '2' (fuzzing, corpus/pcd/regression_type_not_fiu.pcd).
  std::string type2 = header("1", "1", "1", "ascii") + "0 0 1\n";
  type2.replace(type2.find("TYPE F F F"), 10, "TYPE 2 F F");
  expectError(write("type2.pcd", type2), "TYPE");
  // Each key once: PCL takes the last of repeated lines, the size check the first.
  std::string twice = header("1", "1", "1", "ascii") + "0 0 1\n";
  twice.insert(twice.find("WIDTH"), "COUNT 1 1 1\n");
  expectError(write("twice.pcd", twice), "header");
  // A clean header with a comment and CR LF line ends still reads.
  std::string crlf = "# a comment\r\n" + header("1", "1", "1", "ascii") + "0 0 1\n";
  EXPECT_EQ(readPcd(write("crlf.pcd", crlf)).size(), 1u);
}

TEST_F(PcdHeaderLimitsTest, CompressedSizesMustMatchTheHeader) {
  // One point (12 bytes uncompressed), but the body claims 0xffffffff uncompressed bytes.
  std::string body(8, '\0');
  const std::uint32_t sizes[2] = {13, 0xffffffffu};
  body.assign(reinterpret_cast<const char*>(sizes), sizeof sizes);
  body += std::string(1, '\x0b') + std::string(12, '\0');  // one LZF literal run of 12 bytes
  expectError(write("claims_4gb.pcd", header("1", "1", "1", "binary_compressed") + body), "DATA");
  // The same with the right uncompressed size but a compressed size beyond the end.
  const std::uint32_t beyond[2] = {1000, 12};
  std::string body2(reinterpret_cast<const char*>(beyond), sizeof beyond);
  body2 += std::string(1, '\x0b') + std::string(12, '\0');
  expectError(write("beyond.pcd", header("1", "1", "1", "binary_compressed") + body2), "DATA");
  // A field of COUNT 0 (no bytes) made the size check pass over the body and PCL then
  // allocated the 4 GB it claims (fuzzing, corpus/pcd/regression_count_zero_compressed.pcd).
  std::string count0 = header("1", "1", "1", "binary_compressed") + body;
  count0.replace(count0.find("COUNT 1 1 1"), 11, "COUNT 2 1 0");
  expectError(write("count0.pcd", count0), "COUNT");
  std::string semicolon = count0;
  semicolon.replace(semicolon.find("COUNT 2 1 0"), 11, "COUNT 2; 1 1");
  expectError(write("semicolon.pcd", semicolon), "COUNT");
  std::string size3 = header("1", "1", "1", "ascii") + "0 0 1\n";
  size3.replace(size3.find("SIZE 4 4 4"), 10, "SIZE 4 3 4");
  expectError(write("size3.pcd", size3), "SIZE");
  // And correct: one point at the origin.
  const std::uint32_t good[2] = {13, 12};
  std::string body3(reinterpret_cast<const char*>(good), sizeof good);
  body3 += std::string(1, '\x0b') + std::string(12, '\0');
  const PointCloud cloud =
      readPcd(write("good.pcd", header("1", "1", "1", "binary_compressed") + body3));
  ASSERT_EQ(cloud.size(), 1u);
  EXPECT_EQ(cloud.xyz[0], Vec3f::Zero());
}

TEST_F(PcdHeaderLimitsTest, EveryFuzzingRegressionSeedIsAnInputErrorNamingTheFile) {
  // The inputs that crashed the reader while fuzzing (tests/fuzz/corpus/pcd/regression_*),
  // e.g. repeated SIZE/COUNT lines that PCL reads differently from our header check, which
  // sent a field read past the end of a point (AddressSanitizer: heap-buffer-overflow).
  const fs::path corpus = fs::path(SEPMON_SOURCE_DIR) / "tests/fuzz/corpus/pcd";
  int seeds = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(corpus)) {
    if (e.path().filename().string().rfind("regression_", 0) != 0) continue;
    ++seeds;
    try {
      readPcd(e.path().string());
      ADD_FAILURE() << "no error for " << e.path();
    } catch (const InputError& error) {
      EXPECT_EQ(error.file(), e.path().string());
    }
  }
  EXPECT_GE(seeds, 9);
}

}  // namespace
}  // namespace sepmon::perception
