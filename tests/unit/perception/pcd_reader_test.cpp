// PCD files: PCL's own test clouds, every DATA format, organised or not, and broken files.
#include "sepmon/perception/pcd_reader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "sepmon/common/error.hpp"

namespace sepmon::perception {
namespace {
namespace fs = std::filesystem;

const fs::path kPclData = fs::path(SEPMON_SOURCE_DIR) / ".." / "shared" / "data" / "pcl";

class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = fs::temp_directory_path() / ("sepmon_pcd_" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// POINTS of a PCD header, read here without sepmon's or PCL's parser.
long headerPoints(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream tokens(line);
    std::string key;
    tokens >> key;
    long n = -1;
    if (key == "POINTS" && tokens >> n) return n;
    if (key == "DATA") break;
  }
  return -1;
}

std::size_t validCount(const PointCloud& c) {
  std::size_t n = 0;
  for (const Vec3f& p : c.xyz) n += PointCloud::isValid(p) ? 1 : 0;
  return n;
}

TEST(PcdReaderTest, LoadsPclsTestCloudsWithTheirHeaderPointCounts) {
  if (!fs::exists(kPclData)) GTEST_SKIP() << "../shared/data/pcl is absent: " << kPclData;
  // bun0: ASCII with normals; milk: binary_compressed; table scene: organised 640x480
  // binary_compressed with NaN pixels.
  for (const char* name : {"bun0.pcd", "milk.pcd", "table_scene_mug_stereo_textured.pcd"}) {
    const fs::path file = kPclData / name;
    const long points = headerPoints(file);
    ASSERT_GT(points, 0) << name;
    const PointCloud cloud = readPcd(file.string(), 4);
    RecordProperty(std::string(name) + "_points", std::to_string(cloud.size()));
    RecordProperty(std::string(name) + "_valid_points", std::to_string(validCount(cloud)));
    if (cloud.isOrganised()) {
      EXPECT_EQ(static_cast<long>(cloud.size()), points) << name;
      EXPECT_EQ(static_cast<long>(cloud.width) * cloud.height, points) << name;
      EXPECT_LT(validCount(cloud), cloud.size()) << name << " should hold NaN pixels";
    } else {
      EXPECT_EQ(static_cast<long>(cloud.size()), points) << name << " (dense file: no NaN)";
    }
    EXPECT_GT(validCount(cloud), 0u);
    for (std::uint8_t c : cloud.camera) ASSERT_EQ(c, 4);
  }
  const PointCloud table = readPcd((kPclData / "table_scene_mug_stereo_textured.pcd").string());
  EXPECT_EQ(table.width, 640);
  EXPECT_EQ(table.height, 480);
  const PcdHeader h = readPcdHeader((kPclData / "milk.pcd").string());
  EXPECT_EQ(h.points, 13704);
  EXPECT_EQ(h.data, "binary_compressed");
}

// Bitwise equal clouds (NaN where the other has NaN), same layout.
void expectSameCloud(const PointCloud& a, const PointCloud& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  EXPECT_EQ(a.width, b.width) << what;
  EXPECT_EQ(a.height, b.height) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(PointCloud::isValid(a.xyz[i]), PointCloud::isValid(b.xyz[i])) << what << " " << i;
    if (PointCloud::isValid(a.xyz[i])) {
      ASSERT_EQ(a.xyz[i], b.xyz[i]) << what << " " << i;
    }
  }
}

TEST(PcdReaderTest, ReadsPclsTestCloudsExactlyAsPclDoes) {
  if (!fs::exists(kPclData)) GTEST_SKIP() << "../shared/data/pcl is absent: " << kPclData;
  for (const char* name : {"bun0.pcd", "milk.pcd", "table_scene_mug_stereo_textured.pcd"}) {
    const std::string file = (kPclData / name).string();
    PointCloud ours, pcl;
    readPcd(file, ours, 2);
    readPcdPclReference(file, pcl, 2);
    expectSameCloud(ours, pcl, name);
  }
}

// LZF data made of literal runs only (at most 32 bytes each): valid input for any decoder.
std::string lzfLiterals(const std::string& bytes) {
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 32) {
    const std::size_t n = std::min<std::size_t>(32, bytes.size() - i);
    out += static_cast<char>(n - 1);
    out += bytes.substr(i, n);
  }
  return out;
}

TEST(PcdReaderTest, FindsXyzAmongOtherFieldsInEveryFormatAsPclDoes) {
  // Fields before, between and after x, y, z, one with COUNT 3: the offsets differ between
  // binary (point after point) and binary_compressed (field after field). (Float z: PCL's
  // conversion to PointXYZ leaves a double field at 0; ReadsDoubleCoordinates covers F 8.)
  TempDir dir;
  const int n = 7;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<float> intensity(n), x(n), y(n), normal(3 * n);
  std::vector<float> z(n);
  std::vector<std::uint8_t> label(n);
  for (int i = 0; i < n; ++i) {
    intensity[i] = u(rng), x[i] = u(rng), y[i] = u(rng), z[i] = u(rng), label[i] = i;
    for (int k = 0; k < 3; ++k) normal[3 * i + k] = u(rng);
  }
  const std::string header =
      "VERSION 0.7\nFIELDS intensity x normal y z label\nSIZE 4 4 4 4 4 1\n"
      "TYPE F F F F F U\nCOUNT 1 1 3 1 1 1\nWIDTH " +
      std::to_string(n) + "\nHEIGHT 1\nPOINTS " + std::to_string(n) + "\nDATA ";
  const auto bytes = [](const void* p, std::size_t size) {
    return std::string(static_cast<const char*>(p), size);
  };
  std::string binary, by_field;
  for (int i = 0; i < n; ++i)
    binary += bytes(&intensity[i], 4) + bytes(&x[i], 4) + bytes(&normal[3 * i], 12) +
              bytes(&y[i], 4) + bytes(&z[i], 4) + bytes(&label[i], 1);
  by_field = bytes(intensity.data(), 4 * n) + bytes(x.data(), 4 * n) +
             bytes(normal.data(), 12 * n) + bytes(y.data(), 4 * n) + bytes(z.data(), 4 * n) +
             bytes(label.data(), n);
  const std::string packed = lzfLiterals(by_field);
  const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(packed.size()),
                                  static_cast<std::uint32_t>(by_field.size())};
  std::ostringstream ascii;
  ascii.precision(17);
  for (int i = 0; i < n; ++i)
    ascii << intensity[i] << " " << x[i] << " " << normal[3 * i] << " " << normal[3 * i + 1] << " "
          << normal[3 * i + 2] << " " << y[i] << " " << z[i] << " " << int(label[i]) << "\n";
  const std::pair<const char*, std::string> files[] = {
      {"ascii", header + "ascii\n" + ascii.str()},
      {"binary", header + "binary\n" + binary},
      {"binary_compressed", header + "binary_compressed\n" + bytes(sizes, 8) + packed}};
  for (const auto& [format, content] : files) {
    const fs::path file = dir.path() / (std::string(format) + ".pcd");
    std::ofstream(file, std::ios::binary) << content;
    PointCloud ours, pcl;
    readPcd(file.string(), ours);
    readPcdPclReference(file.string(), pcl);
    expectSameCloud(ours, pcl, format);
    ASSERT_EQ(ours.size(), static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i)
      EXPECT_EQ(ours.xyz[i], Vec3f(x[i], y[i], z[i])) << format << " " << i;
  }
}

PointCloud cloudWithNan(bool organised) {
  PointCloud c;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 12 * 10; ++i) {
    Vec3f p(u(rng), u(rng), 2.0f + u(rng));
    if (i % 7 == 3) p.setConstant(std::numeric_limits<float>::quiet_NaN());
    c.push_back(p, 0);
  }
  if (organised) {
    c.width = 12;
    c.height = 10;
  }
  return c;
}

TEST(PcdReaderTest, RoundTripsEveryFormatOrganisedOrNot) {
  TempDir dir;
  for (PcdFormat format : {PcdFormat::kAscii, PcdFormat::kBinary, PcdFormat::kBinaryCompressed}) {
    for (bool organised : {false, true}) {
      const PointCloud source = cloudWithNan(organised);
      const fs::path file = dir.path() / ("c" + std::to_string(static_cast<int>(format)) +
                                          (organised ? "o" : "u") + ".pcd");
      writePcd(file.string(), source, format);
      const PointCloud back = readPcd(file.string(), 1);
      if (organised) {
        // Organised: NaN kept in place, the layout kept.
        ASSERT_EQ(back.size(), source.size());
        EXPECT_EQ(back.width, 12);
        EXPECT_EQ(back.height, 10);
        for (std::size_t i = 0; i < source.size(); ++i) {
          ASSERT_EQ(PointCloud::isValid(back.xyz[i]), PointCloud::isValid(source.xyz[i])) << i;
          if (PointCloud::isValid(source.xyz[i])) {
            ASSERT_LT((back.xyz[i] - source.xyz[i]).norm(), 1e-6f);  // ASCII keeps 8 digits
          }
        }
      } else {
        // Unorganised: NaN points dropped, the others in order.
        ASSERT_EQ(back.size(), validCount(source));
        std::size_t j = 0;
        for (const Vec3f& p : source.xyz)
          if (PointCloud::isValid(p)) {
            ASSERT_LT((back.xyz[j++] - p).norm(), 1e-6f);
          }
      }
    }
  }
}

void expectInputErrorNamingFile(const fs::path& file) {
  try {
    readPcd(file.string());
    ADD_FAILURE() << "no error for " << file;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file.string()) << e.what();
  }
}

TEST(PcdReaderTest, TruncatedFilesGiveAnInputErrorNamingTheFile) {
  TempDir dir;
  PointCloud big;
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 5000; ++i) big.push_back(Vec3f(u(rng), u(rng), u(rng)), 0);
  for (PcdFormat format : {PcdFormat::kAscii, PcdFormat::kBinary, PcdFormat::kBinaryCompressed}) {
    const fs::path file = dir.path() / ("t" + std::to_string(static_cast<int>(format)) + ".pcd");
    writePcd(file.string(), big, format);
    for (double keep : {0.9, 0.5, 0.05}) {
      fs::resize_file(file, static_cast<std::uintmax_t>(fs::file_size(file) * keep));
      SCOPED_TRACE("format " + std::to_string(static_cast<int>(format)) + " keep " +
                   std::to_string(keep));
      expectInputErrorNamingFile(file);
    }
  }
}

TEST(PcdReaderTest, BrokenHeadersAndMissingFilesAreInputErrors) {
  TempDir dir;
  expectInputErrorNamingFile(dir.path() / "absent.pcd");
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir.path() / name) << text;
    return dir.path() / name;
  };
  // POINTS disagrees with WIDTH x HEIGHT.
  expectInputErrorNamingFile(
      write("points.pcd",
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
            "WIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n0 0 0\n1 1 1\n"));
  // No z field.
  expectInputErrorNamingFile(write("noz.pcd",
                                   "VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\n"
                                   "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n0 0\n"));
  // Not a PCD file at all.
  expectInputErrorNamingFile(write("text.pcd", "hello\n"));
  // x as integers.
  expectInputErrorNamingFile(
      write("int.pcd",
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE I I I\nCOUNT 1 1 1\n"
            "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n"));
}

TEST(PcdReaderTest, ReadsDoubleCoordinatesAndDropsNanPoints) {
  TempDir dir;
  const fs::path file = dir.path() / "double.pcd";
  std::ofstream(file) << "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\n"
                         "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n"
                         "0.125 -2.5 3\nnan nan nan\n1e-3 2 4\n";
  const PointCloud c = readPcd(file.string());
  ASSERT_EQ(c.size(), 2u);
  EXPECT_FLOAT_EQ(c.xyz[0].x(), 0.125f);
  EXPECT_FLOAT_EQ(c.xyz[0].y(), -2.5f);
  EXPECT_FLOAT_EQ(c.xyz[1].x(), 0.001f);
}

Camera cameraAt(const std::string& name, const Vec3& t) {
  Camera c;
  c.name = name;
  c.T_world_camera.translation() = t;
  return c;
}

TEST(PcdSequenceTest, FusedLayoutReportsMissingFramesAsInvalid) {
  TempDir dir;
  fs::create_directories(dir.path() / "clouds");
  const PointCloud c = cloudWithNan(false);
  writePcd((dir.path() / "clouds" / "000000.pcd").string(), c, PcdFormat::kBinary);
  writePcd((dir.path() / "clouds" / "000002.pcd").string(), c, PcdFormat::kAscii);
  PcdSequence seq(dir.path().string());
  EXPECT_FALSE(seq.isPerCamera());
  ASSERT_EQ(seq.frames(), (std::vector<long>{0, 2}));
  FusedCloud frame;
  seq.read(2, frame);
  EXPECT_TRUE(frame.complete());
  EXPECT_EQ(frame.cloud.size(), validCount(c));
  EXPECT_EQ(frame.cloud.camera.front(), kNoCamera);
  seq.read(1, frame);
  EXPECT_FALSE(frame.complete());
  EXPECT_TRUE(frame.cloud.empty());
}

TEST(PcdSequenceTest, PerCameraCloudsAreMovedToTheWorldFrame) {
  TempDir dir;
  const std::vector<Camera> cams = {cameraAt("left", Vec3(1, 0, 0)),
                                    cameraAt("right", Vec3(0, 2, 0))};
  fs::create_directories(dir.path() / "clouds" / "left");
  fs::create_directories(dir.path() / "clouds" / "right");
  const PointCloud organised = cloudWithNan(true);
  writePcd((dir.path() / "clouds" / "left" / "000005.pcd").string(), organised,
           PcdFormat::kBinaryCompressed);
  writePcd((dir.path() / "clouds" / "right" / "000005.pcd").string(), organised,
           PcdFormat::kBinary);
  writePcd((dir.path() / "clouds" / "left" / "000006.pcd").string(), organised, PcdFormat::kBinary);
  PcdSequence seq(dir.path().string(), cams);
  ASSERT_TRUE(seq.isPerCamera());
  EXPECT_EQ(seq.frames(), (std::vector<long>{5, 6}));
  FusedCloud frame;
  seq.read(5, frame);
  EXPECT_TRUE(frame.complete());
  const std::size_t valid = validCount(organised);
  ASSERT_EQ(frame.cloud.size(), 2 * valid);
  EXPECT_FALSE(frame.cloud.isOrganised());
  EXPECT_LT((frame.cloud.xyz[0] - (organised.xyz[0] + Vec3f(1, 0, 0))).norm(), 1e-6f);
  EXPECT_EQ(frame.cloud.camera[valid], 1);
  EXPECT_LT((frame.cloud.xyz[valid] - (organised.xyz[0] + Vec3f(0, 2, 0))).norm(), 1e-6f);
  // The camera's own cloud keeps its image layout (for keypoint lifting).
  PointCloud own;
  seq.readCamera(5, 0, own);
  EXPECT_EQ(own.width, 12);
  EXPECT_EQ(own.height, 10);
  // Frame 6 has no right-camera file: incomplete, the left camera still read.
  seq.read(6, frame);
  EXPECT_FALSE(frame.complete());
  EXPECT_EQ(frame.status[1], CameraFrameStatus::kMissing);
  EXPECT_EQ(frame.cloud.size(), valid);
  EXPECT_THROW(seq.readCamera(6, 1, own), InputError);
}

TEST(PcdSequenceTest, AnEmptyOrAbsentFolderIsAnInputError) {
  TempDir dir;
  EXPECT_THROW(PcdSequence{dir.path().string()}, InputError);
  fs::create_directories(dir.path() / "clouds");
  EXPECT_THROW(PcdSequence{dir.path().string()}, InputError);
}

}  // namespace
}  // namespace sepmon::perception
