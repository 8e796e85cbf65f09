#pragma once
// Internal to sepmon_core: ROS bag 2.0 record layout shared by the reader and the writer.
// A record is <u32 header_len><header><u32 data_len><data>; a header is a sequence of
// <u32 len><name>=<value> fields; every header has the one-byte field "op".
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bag_bytes.hpp"

namespace sepmon::io::detail {

inline constexpr char kBagMagic[] = "#ROSBAG V2.0\n";
inline constexpr std::size_t kBagMagicSize = 13;
inline constexpr std::size_t kBagHeaderRecordSize = 4096;  // the bag header record is padded

enum BagOp : std::uint8_t {
  kOpMessage = 0x02,
  kOpBagHeader = 0x03,
  kOpIndex = 0x04,
  kOpChunk = 0x05,
  kOpChunkInfo = 0x06,
  kOpConnection = 0x07,
};

inline const char* opName(int op) {
  switch (op) {
    case kOpMessage:
      return "message data";
    case kOpBagHeader:
      return "bag header";
    case kOpIndex:
      return "index data";
    case kOpChunk:
      return "chunk";
    case kOpChunkInfo:
      return "chunk info";
    case kOpConnection:
      return "connection";
    default:
      return "unknown";
  }
}

/// Builds a record header field by field.
class HeaderBuilder {
 public:
  HeaderBuilder& op(std::uint8_t v) { return raw("op", &v, 1); }
  HeaderBuilder& u32(const char* name, std::uint32_t v) {
    std::uint8_t b[4];
    for (int i = 0; i < 4; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
    return raw(name, b, 4);
  }
  HeaderBuilder& u64(const char* name, std::uint64_t v) {
    std::uint8_t b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
    return raw(name, b, 8);
  }
  HeaderBuilder& time(const char* name, std::uint64_t ns) {
    std::vector<std::uint8_t> b;
    appendTimeNs(b, ns);
    return raw(name, b.data(), b.size());
  }
  HeaderBuilder& str(const char* name, const std::string& v) {
    return raw(name, v.data(), v.size());
  }
  HeaderBuilder& raw(const std::string& name, const void* value, std::size_t size) {
    appendU32(bytes_, static_cast<std::uint32_t>(name.size() + 1 + size));
    appendBytes(bytes_, name.data(), name.size());
    bytes_.push_back('=');
    appendBytes(bytes_, value, size);
    return *this;
  }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<std::uint8_t> bytes_;
};

/// Appends a whole record <header_len><header><data_len><data> to `out`.
inline void appendRecord(std::vector<std::uint8_t>& out, const std::vector<std::uint8_t>& header,
                         const std::uint8_t* data, std::size_t size) {
  appendU32(out, static_cast<std::uint32_t>(header.size()));
  appendBytes(out, header.data(), header.size());
  appendU32(out, static_cast<std::uint32_t>(size));
  appendBytes(out, data, size);
}

/// The fields of a parsed record header (names and raw values, in file order).
struct RecordHeader {
  std::vector<std::pair<std::string, std::string>> fields;
  const std::string* find(const std::string& name) const {
    for (const auto& f : fields)
      if (f.first == name) return &f.second;
    return nullptr;
  }
};

}  // namespace sepmon::io::detail
