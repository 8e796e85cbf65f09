#include "sepmon/perception/pcd_reader.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "sepmon/common/error.hpp"

namespace sepmon::perception {
namespace fs = std::filesystem;
namespace {

constexpr int kMaxHeaderLines = 1000;

long parseCount(const std::string& path, const std::string& field, std::istringstream& tokens) {
  long value = -1;
  if (!(tokens >> value) || value < 0)
    throw InputError("must be a non-negative integer", path, -1, field);
  return value;
}

/// "000042.pcd" -> 42; -1 for any other name.
long frameNumber(const fs::path& file) {
  if (file.extension() != ".pcd") return -1;
  const std::string stem = file.stem().string();
  if (stem.size() < 6 || stem.size() > 12) return -1;
  if (!std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stol(stem);
}

void collectFrames(const fs::path& dir, std::set<long>& frames) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const long f = frameNumber(it->path());
    if (f >= 0) frames.insert(f);
  }
}

std::string frameFile(long frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%06ld.pcd", frame);
  return name;
}

struct XyzField {
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
};

double fieldValue(const std::uint8_t* point, const XyzField& f) {
  if (f.datatype == pcl::PCLPointField::FLOAT32) {
    float v;
    std::memcpy(&v, point + f.offset, sizeof v);
    return v;
  }
  double v;
  std::memcpy(&v, point + f.offset, sizeof v);
  return v;
}

// What the header promises must fit in the file, checked before PCL allocates it: an ASCII
// body needs at least a byte per point, a binary one POINTS x point size bytes, and a
// binary_compressed one starts with its compressed and uncompressed sizes, the latter exactly
// POINTS x point size (PCL would otherwise allocate whatever those 4 bytes say, up to 4 GB).
void checkBodySize(const std::string& path, const PcdHeader& header) {
  std::ifstream file(path, std::ios::binary);
  std::vector<long> size, count;
  std::string line;
  for (int n = 0; n < kMaxHeaderLines && std::getline(file, line); ++n) {
    std::istringstream tokens(line);
    std::string key;
    tokens >> key;
    std::vector<long>* target = key == "SIZE" ? &size : key == "COUNT" ? &count : nullptr;
    // Every entry a plain integer: PCL reads "2;" as 2 where a stream stops before it.
    for (std::string token; target != nullptr && tokens >> token;) {
      char* end = nullptr;
      errno = 0;
      const long v = std::strtol(token.c_str(), &end, 10);
      if (end == token.c_str() || *end != '\0' || errno == ERANGE)
        throw InputError(key + " entry '" + token + "' is not an integer", path, -1, key);
      target->push_back(v);
    }
    if (key == "DATA") break;
  }
  const std::streamoff body = file.tellg();
  file.seekg(0, std::ios::end);
  const long available = body < 0 ? 0 : static_cast<long>(file.tellg() - body);
  if (count.empty()) count.assign(size.size(), 1);
  long point_size = 0;
  // PCL would accept a COUNT of 0 (a field of no bytes) and then trust the body's own size
  // words; a field has 1, 2, 4 or 8 bytes and at least one element (PCD v0.7).
  for (std::size_t i = 0; i < size.size() && i < count.size(); ++i) {
    if (size[i] != 1 && size[i] != 2 && size[i] != 4 && size[i] != 8)
      throw InputError("SIZE " + std::to_string(size[i]) + " of field " + std::to_string(i) +
                           " is not 1, 2, 4 or 8",
                       path, -1, "SIZE");
    if (count[i] < 1 || count[i] > (1L << 20))
      throw InputError("COUNT " + std::to_string(count[i]) + " of field " + std::to_string(i) +
                           " is not in [1, 2^20]",
                       path, -1, "COUNT");
    point_size += size[i] * count[i];
  }
  if (size.size() != header.fields.size() || count.size() != size.size() || point_size == 0)
    return;  // PCL rejects an inconsistent header itself
  long needed = 0;
  if (__builtin_mul_overflow(header.points, point_size, &needed))
    throw InputError("POINTS x point size is too large", path, -1, "POINTS");
  const auto fail = [&](const std::string& why) {
    throw InputError(why + " (truncated or corrupt " + header.data + " body)", path, -1, "DATA");
  };
  if (header.data == "ascii" && header.points > available)
    fail("the header promises " + std::to_string(header.points) + " points in " +
         std::to_string(available) + " bytes");
  if (header.data == "binary" && needed > available)
    fail(std::to_string(needed) + " bytes of points expected, " + std::to_string(available) +
         " in the file");
  if (header.data == "binary_compressed") {
    std::uint32_t sizes[2] = {0, 0};
    file.seekg(body);
    if (available < 8 || !file.read(reinterpret_cast<char*>(sizes), sizeof sizes))
      fail("no compressed data sizes");
    if (static_cast<long>(sizes[1]) != needed)
      fail("uncompressed size " + std::to_string(sizes[1]) + " != POINTS x point size " +
           std::to_string(needed));
    if (static_cast<long>(sizes[0]) > available - 8)
      fail("compressed size " + std::to_string(sizes[0]) + " beyond the end of the file");
  }
}

}  // namespace

PcdHeader readPcdHeader(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError("cannot open the PCD file", path);
  PcdHeader h;
  bool has_points = false, has_width = false, has_height = false;
  long sizes = -1, types = -1, counts = -1;  // entries of SIZE, TYPE, COUNT (-1: no line)
  std::set<std::string> seen;
  const auto entries = [](std::istringstream& tokens) {
    long n = 0;
    for (std::string t; tokens >> t;) ++n;
    return n;
  };
  std::string line;
  for (int n = 0; n < kMaxHeaderLines && std::getline(file, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // The header is text: a control or non-ASCII byte is corruption, and PCL's own header
    // parser dereferences null on some of them (found by fuzzing, issue 9).
    for (const char ch : line) {
      const auto b = static_cast<unsigned char>(ch);
      if ((b < 0x20 && b != '\t') || b > 0x7e)
        throw InputError(
            "header line " + std::to_string(n + 1) + " holds a byte that is not printable ASCII",
            path, -1, "header");
    }
    if (line.empty() || line[0] == '#') continue;
    std::istringstream tokens(line);
    std::string key;
    tokens >> key;
    // A key given twice is read differently by PCL (the last wins per key) and by us.
    if (!seen.insert(key).second)
      throw InputError("header key '" + key + "' repeated on line " + std::to_string(n + 1), path,
                       -1, "header");
    if (key == "VERSION") {
      tokens >> h.version;
    } else if (key == "FIELDS") {
      for (std::string f; tokens >> f;) h.fields.push_back(f);
    } else if (key == "SIZE") {
      sizes = entries(tokens);
    } else if (key == "TYPE") {
      std::istringstream copy(tokens.str());
      std::string skip, type;
      copy >> skip;
      while (copy >> type)
        if (type != "F" && type != "I" && type != "U")
          throw InputError("TYPE entry '" + type + "' is not F, I or U", path, -1, "TYPE");
      types = entries(tokens);
    } else if (key == "COUNT") {
      counts = entries(tokens);
    } else if (key == "WIDTH") {
      h.width = parseCount(path, "WIDTH", tokens);
      has_width = true;
    } else if (key == "HEIGHT") {
      h.height = parseCount(path, "HEIGHT", tokens);
      has_height = true;
    } else if (key == "POINTS") {
      h.points = parseCount(path, "POINTS", tokens);
      has_points = true;
    } else if (key == "DATA") {
      tokens >> h.data;
      break;
    } else if (key != "VIEWPOINT") {
      throw InputError("unknown header key '" + key + "' on line " + std::to_string(n + 1), path,
                       -1, "header");
    }
  }
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
    throw InputError("missing or unknown DATA type '" + h.data + "'", path, -1, "DATA");
  if (h.fields.empty()) throw InputError("header has no FIELDS", path, -1, "FIELDS");
  // One SIZE and TYPE (and COUNT, when given) per field: PCL indexes them by field without
  // checking (a header without SIZE crashed it, found by fuzzing).
  const auto fields = static_cast<long>(h.fields.size());
  for (const auto& [n, key] :
       {std::pair{sizes, "SIZE"}, std::pair{types, "TYPE"}, std::pair{counts, "COUNT"}}) {
    if (n == -1 && std::string(key) == "COUNT") continue;
    if (n != fields)
      throw InputError(
          n < 0 ? std::string("header has no ") + key
                : std::to_string(n) + " entries for " + std::to_string(fields) + " FIELDS",
          path, -1, key);
  }
  if (!has_width) throw InputError("header has no WIDTH", path, -1, "WIDTH");
  if (!has_height) h.height = 1;
  // PCL holds WIDTH and HEIGHT as 32-bit counts; their product must not overflow either.
  constexpr long kMaxCount = 0xffffffffL;
  for (const auto& [count, field] : {std::pair{h.width, "WIDTH"}, std::pair{h.height, "HEIGHT"}})
    if (count > kMaxCount)
      throw InputError("must be at most " + std::to_string(kMaxCount), path, -1, field);
  long width_x_height = 0;
  if (__builtin_mul_overflow(h.width, h.height, &width_x_height))
    throw InputError("WIDTH x HEIGHT is too large", path, -1, "POINTS");
  if (!has_points) h.points = width_x_height;
  if (h.points != width_x_height)
    throw InputError("POINTS " + std::to_string(h.points) + " != WIDTH x HEIGHT " +
                         std::to_string(h.width) + " x " + std::to_string(h.height),
                     path, -1, "POINTS");
  return h;
}

void readPcd(const std::string& path, PointCloud& out, std::uint8_t camera_index) {
  const PcdHeader header = readPcdHeader(path);
  checkBodySize(path, header);
  pcl::PCLPointCloud2 cloud;
  // PCL checks the body against the header (sizes, compressed length) and fails on a short
  // file; it reports why on stderr.
  int status = -1;
  try {
    status = pcl::io::loadPCDFile(path, cloud);
  } catch (const std::exception& e) {  // PCL 1.13 indexes some header lines unchecked (.at())
    throw InputError(std::string("PCL cannot parse the file: ") + e.what(), path, -1, "header");
  }
  if (status < 0)
    throw InputError("PCL cannot read the data (truncated or corrupt " + header.data + " body)",
                     path);
  const std::size_t n = static_cast<std::size_t>(cloud.width) * cloud.height;
  if (static_cast<long>(n) != header.points || cloud.data.size() < n * cloud.point_step)
    throw InputError("read " + std::to_string(n) + " points, the header says " +
                         std::to_string(header.points) + " (truncated file?)",
                     path, -1, "POINTS");
  XyzField xyz[3];
  const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    const auto it = std::find_if(cloud.fields.begin(), cloud.fields.end(),
                                 [&](const pcl::PCLPointField& f) { return f.name == names[a]; });
    if (it == cloud.fields.end())
      throw InputError(std::string("no '") + names[a] + "' field", path, -1, "FIELDS");
    if (it->datatype != pcl::PCLPointField::FLOAT32 && it->datatype != pcl::PCLPointField::FLOAT64)
      throw InputError(std::string("field '") + names[a] + "' must be float (F 4 or F 8)", path, -1,
                       "TYPE");
    xyz[a] = {it->offset, it->datatype};
    // PCL derives the offsets from the header; a header it reads differently from ours (a
    // repeated SIZE or COUNT line, found by fuzzing) must not send a read past the point.
    const std::uint32_t bytes = it->datatype == pcl::PCLPointField::FLOAT32 ? 4 : 8;
    if (static_cast<std::uint64_t>(it->offset) + bytes > cloud.point_step)
      throw InputError(std::string("field '") + names[a] + "' lies beyond the point's " +
                           std::to_string(cloud.point_step) + " bytes",
                       path, -1, "SIZE");
  }
  if (static_cast<std::uint64_t>(cloud.row_step) * cloud.height > cloud.data.size() ||
      static_cast<std::uint64_t>(cloud.point_step) * cloud.width > cloud.row_step)
    throw InputError("the data holds fewer bytes than its rows need (corrupt header)", path, -1,
                     "DATA");
  const bool organised = cloud.height > 1;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.clear();
  out.resize(n);
  std::size_t kept = 0;
  for (std::size_t r = 0; r < cloud.height; ++r) {
    const std::uint8_t* row = cloud.data.data() + r * cloud.row_step;
    for (std::size_t c = 0; c < cloud.width; ++c) {
      const std::uint8_t* point = row + c * cloud.point_step;
      Vec3f p(static_cast<float>(fieldValue(point, xyz[0])),
              static_cast<float>(fieldValue(point, xyz[1])),
              static_cast<float>(fieldValue(point, xyz[2])));
      if (!p.allFinite()) {
        if (!organised) continue;
        p.setConstant(nan);
      }
      out.xyz[kept] = p;
      out.camera[kept] = camera_index;
      ++kept;
    }
  }
  out.resize(kept);
  if (organised) {
    out.width = static_cast<int>(cloud.width);
    out.height = static_cast<int>(cloud.height);
  }
}

PointCloud readPcd(const std::string& path, std::uint8_t camera_index) {
  PointCloud cloud;
  readPcd(path, cloud, camera_index);
  return cloud;
}

void writePcd(const std::string& path, const PointCloud& cloud, PcdFormat format) {
  pcl::PointCloud<pcl::PointXYZ> out;
  out.resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    out[i] = pcl::PointXYZ(cloud.xyz[i].x(), cloud.xyz[i].y(), cloud.xyz[i].z());
  if (cloud.isOrganised()) {
    out.width = static_cast<std::uint32_t>(cloud.width);
    out.height = static_cast<std::uint32_t>(cloud.height);
    out.is_dense = false;
  } else {
    out.width = static_cast<std::uint32_t>(cloud.size());
    out.height = 1;
    out.is_dense = true;
  }
  int rc = -1;
  switch (format) {
    case PcdFormat::kAscii:
      rc = pcl::io::savePCDFileASCII(path, out);
      break;
    case PcdFormat::kBinary:
      rc = pcl::io::savePCDFileBinary(path, out);
      break;
    case PcdFormat::kBinaryCompressed:
      rc = pcl::io::savePCDFileBinaryCompressed(path, out);
      break;
  }
  if (rc < 0) throw std::runtime_error(path + ": cannot write the PCD file");
}

PcdSequence::PcdSequence(const std::string& root, const std::vector<Camera>& cameras)
    : root_(root), cameras_(cameras) {
  const fs::path clouds = fs::path(root) / "clouds";
  if (!fs::is_directory(clouds))
    throw InputError("no clouds/ folder in the PCD sequence", root, -1, "clouds");
  std::set<long> frames;
  for (const Camera& c : cameras_)
    if (c.has_depth && !c.name.empty() && fs::is_directory(clouds / c.name)) per_camera_ = true;
  if (per_camera_) {
    for (const Camera& c : cameras_)
      if (c.has_depth) collectFrames(clouds / c.name, frames);
  } else {
    collectFrames(clouds, frames);
  }
  frames_.assign(frames.begin(), frames.end());
  if (frames_.empty())
    throw InputError(
        "no <frame:06d>.pcd file in clouds/" + std::string(per_camera_ ? "<camera>/" : ""), root,
        -1, "clouds");
}

std::string PcdSequence::path(long frame, std::size_t camera) const {
  fs::path p = fs::path(root_) / "clouds";
  if (per_camera_) p /= cameras_.at(camera).name;
  return (p / frameFile(frame)).string();
}

void PcdSequence::readCamera(long frame, std::size_t camera, PointCloud& out) const {
  if (!per_camera_) throw std::logic_error("PcdSequence::readCamera: fused layout");
  if (camera >= cameras_.size() || camera >= kNoCamera)
    throw std::invalid_argument("PcdSequence::readCamera: no camera " + std::to_string(camera));
  const std::string file = path(frame, camera);
  if (!fs::exists(file)) throw InputError("missing PCD file", file, frame);
  readPcd(file, out, static_cast<std::uint8_t>(camera));
}

void PcdSequence::read(long frame, FusedCloud& out) {
  out.clear();
  if (!per_camera_) {
    const std::string file = path(frame);
    if (!fs::exists(file)) {
      out.status.push_back(CameraFrameStatus::kMissing);
      return;
    }
    readPcd(file, out.cloud, kNoCamera);
    out.status.push_back(CameraFrameStatus::kOk);
    out.valid_depth_pixels = out.cropped_points = out.cloud.size();
    return;
  }
  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    if (!cameras_[c].has_depth) {
      out.status.push_back(CameraFrameStatus::kNoDepth);
      continue;
    }
    const std::string file = path(frame, c);
    if (!fs::exists(file)) {
      out.status.push_back(CameraFrameStatus::kMissing);
      continue;
    }
    readPcd(file, scratch_, static_cast<std::uint8_t>(c));
    out.status.push_back(CameraFrameStatus::kOk);
    const Eigen::Isometry3f T = cameras_[c].T_world_camera.cast<float>();
    for (std::size_t i = 0; i < scratch_.size(); ++i)
      if (PointCloud::isValid(scratch_.xyz[i]))
        out.cloud.push_back(T * scratch_.xyz[i], scratch_.camera[i]);
  }
  out.valid_depth_pixels = out.cropped_points = out.cloud.size();
}

}  // namespace sepmon::perception
