#pragma once
// Internal to sepmon_core: little-endian byte access for ROS bag records and ROS 1 message
// serialisation (both little-endian, strings and arrays prefixed by a uint32 length).
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "sepmon/common/error.hpp"

namespace sepmon::io::detail {

inline std::uint32_t loadU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}
inline std::uint64_t loadU64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(loadU32(p)) | static_cast<std::uint64_t>(loadU32(p + 4)) << 32;
}
inline void appendU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void appendU64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  appendU32(out, static_cast<std::uint32_t>(v));
  appendU32(out, static_cast<std::uint32_t>(v >> 32));
}
inline void appendBytes(std::vector<std::uint8_t>& out, const void* p, std::size_t n) {
  const auto* b = static_cast<const std::uint8_t*>(p);
  out.insert(out.end(), b, b + n);
}

/// Bag time (uint32 sec, uint32 nsec) <-> nanoseconds.
inline std::uint64_t loadTimeNs(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(loadU32(p)) * 1000000000ull + loadU32(p + 4);
}
inline void appendTimeNs(std::vector<std::uint8_t>& out, std::uint64_t ns) {
  appendU32(out, static_cast<std::uint32_t>(ns / 1000000000ull));
  appendU32(out, static_cast<std::uint32_t>(ns % 1000000000ull));
}

/// Reads a serialised ROS 1 message field by field; running past the end throws InputError
/// naming `context` (file and topic), the field and the byte position.
class RosCursor {
 public:
  RosCursor(const std::uint8_t* data, std::size_t size, const std::string& context)
      : p_(data), n_(size), context_(context) {}
  std::size_t position() const { return pos_; }
  std::size_t remaining() const { return n_ - pos_; }
  const std::uint8_t* take(std::size_t bytes, const char* field) {
    if (bytes > n_ - pos_)
      throw InputError("message ends at byte " + std::to_string(n_) + " while reading " +
                           std::to_string(bytes) + " bytes at byte " + std::to_string(pos_),
                       context_, -1, field);
    const std::uint8_t* at = p_ + pos_;
    pos_ += bytes;
    return at;
  }
  std::uint8_t u8(const char* field) { return *take(1, field); }
  std::uint32_t u32(const char* field) { return loadU32(take(4, field)); }
  float f32(const char* field) {
    const std::uint32_t bits = u32(field);
    float v;
    std::memcpy(&v, &bits, 4);
    return v;
  }
  double f64(const char* field) {
    const std::uint64_t bits = loadU64(take(8, field));
    double v;
    std::memcpy(&v, &bits, 8);
    return v;
  }
  void string(std::string& out, const char* field) {
    const std::uint32_t len = u32(field);
    const std::uint8_t* s = take(len, field);
    out.assign(reinterpret_cast<const char*>(s), len);
  }
  /// A uint32 element count whose elements of `element_size` bytes must fit in the rest.
  std::uint32_t count(std::size_t element_size, const char* field) {
    const std::uint32_t c = u32(field);
    if (element_size > 0 && c > remaining() / element_size)
      throw InputError("array of " + std::to_string(c) + " elements does not fit in the " +
                           std::to_string(remaining()) + " bytes left at byte " +
                           std::to_string(pos_),
                       context_, -1, field);
    return c;
  }
  const std::string& context() const { return context_; }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
  const std::string& context_;
};

/// Appends ROS 1 serialised fields.
class RosBuffer {
 public:
  explicit RosBuffer(std::vector<std::uint8_t>& out) : out_(out) {}
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u32(std::uint32_t v) { appendU32(out_, v); }
  void f32(float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, 4);
    appendU32(out_, bits);
  }
  void f64(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, 8);
    appendU64(out_, bits);
  }
  void string(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    appendBytes(out_, s.data(), s.size());
  }
  void bytes(const void* p, std::size_t n) { appendBytes(out_, p, n); }

 private:
  std::vector<std::uint8_t>& out_;
};

}  // namespace sepmon::io::detail
