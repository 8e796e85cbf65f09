#include "pcd_layout.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "sepmon/common/error.hpp"

namespace sepmon::perception::pcd {
namespace {

constexpr int kMaxHeaderLines = 1000;
constexpr long kMaxCount = 0xffffffffL;  // WIDTH, HEIGHT: 32-bit in the format's writers
constexpr long kMaxElements = 1L << 20;  // COUNT of one field

long parseCount(const std::string& path, const std::string& field, std::istringstream& tokens) {
  std::string token;
  tokens >> token;
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(token.c_str(), &end, 10);
  if (token.empty() || *end != '\0' || errno == ERANGE || value < 0)
    throw InputError("must be a non-negative integer, not '" + token + "'", path, -1, field);
  return value;
}

std::vector<long> integers(const std::string& path, const std::string& key,
                           std::istringstream& tokens) {
  std::vector<long> out;
  for (std::string token; tokens >> token;) {
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(token.c_str(), &end, 10);
    if (*end != '\0' || errno == ERANGE)
      throw InputError(key + " entry '" + token + "' is not an integer", path, -1, key);
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> words(std::istringstream& tokens) {
  std::vector<std::string> out;
  for (std::string t; tokens >> t;) out.push_back(t);
  return out;
}

[[noreturn]] void bodyError(const std::string& path, const std::string& data,
                            const std::string& why) {
  throw InputError(why + " (truncated or corrupt " + data + " body)", path, -1, "DATA");
}

// Where each of x, y, z is: the field's first element.
struct Coordinate {
  long offset = 0;       // bytes into a point: the fields before it
  long token = 0;        // token index in an ascii line
  int size = 4;          // bytes of the value
  long field_bytes = 4;  // bytes of its field per point (all its elements)
};

double value(const std::uint8_t* p, int size) {
  if (size == 4) {
    float v;
    std::memcpy(&v, p, sizeof v);
    return v;
  }
  double v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

void coordinates(const std::string& path, const Layout& layout, Coordinate (&xyz)[3]) {
  const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    long offset = 0, token = 0;
    bool found = false;
    for (const Field& f : layout.fields) {
      if (f.name == names[a]) {
        if (f.type != 'F' || (f.size != 4 && f.size != 8))
          throw InputError(std::string("field '") + names[a] + "' must be float (F 4 or F 8)", path,
                           -1, "TYPE");
        xyz[a] = {offset, token, f.size, f.bytes()};
        found = true;
        break;
      }
      offset += f.bytes();
      token += f.count;
    }
    if (!found) throw InputError(std::string("no '") + names[a] + "' field", path, -1, "FIELDS");
  }
}

// One point's coordinates into the cloud: organised keeps every point (NaN when not finite).
void store(Vec3f p, bool organised, std::uint8_t camera, PointCloud& out) {
  if (!p.allFinite()) {
    if (!organised) return;
    p.setConstant(std::numeric_limits<float>::quiet_NaN());
  }
  out.push_back(p, camera);
}

void readAscii(const std::string& path, const Layout& layout, const Coordinate (&xyz)[3],
               bool organised, std::uint8_t camera, PointCloud& out) {
  std::ifstream file(path, std::ios::binary);
  file.seekg(layout.body_offset);
  long tokens_per_point = 0;
  for (const Field& f : layout.fields) tokens_per_point += f.count;
  std::vector<std::string> tokens;
  std::string line;
  long points = 0;
  while (points < layout.header.points && std::getline(file, line)) {
    std::istringstream in(line);
    tokens.clear();
    for (std::string t; in >> t;) tokens.push_back(t);
    if (tokens.empty()) continue;  // blank lines between points
    if (static_cast<long>(tokens.size()) != tokens_per_point)
      throw InputError("point " + std::to_string(points) + " has " + std::to_string(tokens.size()) +
                           " values, the fields need " + std::to_string(tokens_per_point),
                       path, -1, "DATA");
    Vec3f p;
    for (int a = 0; a < 3; ++a) {
      const std::string& t = tokens[static_cast<std::size_t>(xyz[a].token)];
      char* end = nullptr;
      const double v = std::strtod(t.c_str(), &end);
      if (*end != '\0')
        throw InputError("point " + std::to_string(points) + ": '" + t + "' is not a number", path,
                         -1, "DATA");
      p[a] = static_cast<float>(v);
    }
    store(p, organised, camera, out);
    ++points;
  }
  if (points < layout.header.points)
    bodyError(path, "ascii",
              std::to_string(points) + " of " + std::to_string(layout.header.points) + " points");
}

}  // namespace

Layout readLayout(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError("cannot open the PCD file", path);
  Layout layout;
  PcdHeader& h = layout.header;
  bool has_points = false, has_width = false, has_height = false;
  std::vector<long> sizes, counts;
  std::vector<std::string> types;
  bool has_size = false, has_type = false, has_count = false;
  std::set<std::string> seen;
  std::string line;
  for (int n = 0; n < kMaxHeaderLines && std::getline(file, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // The header is text: a control or non-ASCII byte is corruption.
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
    if (!seen.insert(key).second)
      throw InputError("header key '" + key + "' repeated on line " + std::to_string(n + 1), path,
                       -1, "header");
    if (key == "VERSION") {
      tokens >> h.version;
    } else if (key == "FIELDS") {
      h.fields = words(tokens);
    } else if (key == "SIZE") {
      sizes = integers(path, key, tokens), has_size = true;
    } else if (key == "TYPE") {
      types = words(tokens), has_type = true;
    } else if (key == "COUNT") {
      counts = integers(path, key, tokens), has_count = true;
    } else if (key == "WIDTH") {
      h.width = parseCount(path, "WIDTH", tokens), has_width = true;
    } else if (key == "HEIGHT") {
      h.height = parseCount(path, "HEIGHT", tokens), has_height = true;
    } else if (key == "POINTS") {
      h.points = parseCount(path, "POINTS", tokens), has_points = true;
    } else if (key == "DATA") {
      tokens >> h.data;
      layout.body_offset = file.tellg();
      break;
    } else if (key != "VIEWPOINT") {
      throw InputError("unknown header key '" + key + "' on line " + std::to_string(n + 1), path,
                       -1, "header");
    }
  }
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
    throw InputError("missing or unknown DATA type '" + h.data + "'", path, -1, "DATA");
  if (h.fields.empty()) throw InputError("header has no FIELDS", path, -1, "FIELDS");
  const std::size_t nf = h.fields.size();
  if (!has_count) counts.assign(nf, 1);
  for (const auto& [given, n, key] :
       {std::tuple{has_size, sizes.size(), "SIZE"}, std::tuple{has_type, types.size(), "TYPE"},
        std::tuple{true, counts.size(), "COUNT"}}) {
    if (!given) throw InputError(std::string("header has no ") + key, path, -1, key);
    if (n != nf)
      throw InputError(std::to_string(n) + " entries for " + std::to_string(nf) + " FIELDS", path,
                       -1, key);
  }
  for (std::size_t i = 0; i < nf; ++i) {
    Field f;
    f.name = h.fields[i];
    if (sizes[i] != 1 && sizes[i] != 2 && sizes[i] != 4 && sizes[i] != 8)
      throw InputError(
          "SIZE " + std::to_string(sizes[i]) + " of field '" + f.name + "' is not 1, 2, 4 or 8",
          path, -1, "SIZE");
    if (types[i] != "F" && types[i] != "I" && types[i] != "U")
      throw InputError("TYPE entry '" + types[i] + "' is not F, I or U", path, -1, "TYPE");
    if (counts[i] < 1 || counts[i] > kMaxElements)
      throw InputError(
          "COUNT " + std::to_string(counts[i]) + " of field '" + f.name + "' is not in [1, 2^20]",
          path, -1, "COUNT");
    f.size = static_cast<int>(sizes[i]);
    f.type = types[i][0];
    f.count = counts[i];
    layout.point_bytes += f.bytes();  // <= 1000 fields x 8 x 2^20: no overflow
    layout.fields.push_back(f);
  }
  if (!has_width) throw InputError("header has no WIDTH", path, -1, "WIDTH");
  if (!has_height) h.height = 1;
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
  if (__builtin_mul_overflow(h.points, layout.point_bytes, &layout.body_bytes))
    throw InputError("POINTS x point size is too large", path, -1, "POINTS");
  file.seekg(0, std::ios::end);
  layout.file_bytes = static_cast<long>(file.tellg());
  // What the header promises must fit in the file before anything is allocated for it.
  const long available = layout.file_bytes - static_cast<long>(layout.body_offset);
  if (h.data == "ascii" && 2 * h.points > available)  // at least "0\n" per point
    bodyError(path, h.data,
              "the header promises " + std::to_string(h.points) + " points in " +
                  std::to_string(available) + " bytes");
  if (h.data == "binary" && layout.body_bytes > available)
    bodyError(path, h.data,
              std::to_string(layout.body_bytes) + " bytes of points expected, " +
                  std::to_string(available) + " in the file");
  if (h.data == "binary_compressed" && available < 8)
    bodyError(path, h.data, "no compressed data sizes");
  return layout;
}

void readBody(const std::string& path, const Layout& layout, PointCloud& out,
              std::uint8_t camera_index) {
  Coordinate xyz[3];
  coordinates(path, layout, xyz);
  const PcdHeader& h = layout.header;
  const bool organised = h.height > 1;
  out.clear();
  out.reserve(static_cast<std::size_t>(h.points));
  if (h.data == "ascii") {
    readAscii(path, layout, xyz, organised, camera_index, out);
  } else {
    std::ifstream file(path, std::ios::binary);
    file.seekg(layout.body_offset);
    std::vector<std::uint8_t> body(static_cast<std::size_t>(layout.body_bytes));
    if (h.data == "binary") {
      if (!file.read(reinterpret_cast<char*>(body.data()), layout.body_bytes))
        bodyError(path, h.data, "short body");
    } else {
      // Compressed and uncompressed sizes, then LZF data of the fields one after the other
      // (all points' x, then all y, ...).
      std::uint32_t sizes[2] = {0, 0};
      if (!file.read(reinterpret_cast<char*>(sizes), sizeof sizes))
        bodyError(path, h.data, "no compressed data sizes");
      if (static_cast<long>(sizes[1]) != layout.body_bytes)
        bodyError(path, h.data,
                  "uncompressed size " + std::to_string(sizes[1]) + " != POINTS x point size " +
                      std::to_string(layout.body_bytes));
      const long available = layout.file_bytes - static_cast<long>(layout.body_offset) - 8;
      if (static_cast<long>(sizes[0]) > available)
        bodyError(path, h.data,
                  "compressed size " + std::to_string(sizes[0]) + " beyond the end of the file");
      std::vector<std::uint8_t> packed(sizes[0]);
      if (!file.read(reinterpret_cast<char*>(packed.data()), sizes[0]) ||
          !lzfDecompress(packed.data(), packed.size(), body.data(), body.size()))
        bodyError(path, h.data, "the LZF data does not decompress to the header's size");
    }
    // Binary: point after point; compressed: field after field, so a field starts after
    // the fields before it for all points.
    const bool by_field = h.data == "binary_compressed";
    for (long i = 0; i < h.points; ++i) {
      Vec3f p;
      for (int a = 0; a < 3; ++a) {
        const long at = by_field ? xyz[a].offset * h.points + i * xyz[a].field_bytes
                                 : i * layout.point_bytes + xyz[a].offset;
        p[a] = static_cast<float>(value(body.data() + at, xyz[a].size));
      }
      store(p, organised, camera_index, out);
    }
  }
  if (organised) {
    out.width = static_cast<int>(h.width);
    out.height = static_cast<int>(h.height);
  }
}

bool lzfDecompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                   std::size_t out_size) {
  std::size_t i = 0, o = 0;
  while (i < in_size) {
    const unsigned ctrl = in[i++];
    if (ctrl < 32) {  // a literal run of ctrl + 1 bytes
      const std::size_t n = ctrl + 1;
      if (n > in_size - i || n > out_size - o) return false;
      std::memcpy(out + o, in + i, n);
      i += n;
      o += n;
      continue;
    }
    // A back reference: length (ctrl >> 5) + 2, extended by a byte when it is 7 + 2; offset
    // ((ctrl & 31) << 8) + next byte + 1 back from the output position.
    std::size_t n = ctrl >> 5;
    if (n == 7) {
      if (i >= in_size) return false;
      n += in[i++];
    }
    if (i >= in_size) return false;
    const std::size_t back = ((ctrl & 31u) << 8) + in[i++] + 1;
    n += 2;
    if (back > o || n > out_size - o) return false;
    for (std::size_t k = 0; k < n; ++k, ++o) out[o] = out[o - back];  // may overlap
  }
  return o == out_size;
}

}  // namespace sepmon::perception::pcd
