#pragma once
// Internal to sepmon_core: the chunk codecs of ROS bag 2.0 ("none", "bz2", "lz4").
// "lz4" is the LZ4 *frame* format as ROS's roslz4 writes it (magic 0x184D2204, independent
// blocks, content checksum, no block checksums, no content size).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sepmon/io/bag_writer.hpp"

namespace sepmon::io::detail {

/// The bag header value of a compression ("none", "bz2", "lz4").
const char* compressionName(BagCompression compression);

void compressChunk(BagCompression compression, const std::vector<std::uint8_t>& in,
                   std::vector<std::uint8_t>& out);

/// Decompresses chunk data; `where` names the file and chunk for errors (InputError).
/// Keeps its LZ4 context between calls (one per reader).
class ChunkDecompressor {
 public:
  ChunkDecompressor();
  ~ChunkDecompressor();
  ChunkDecompressor(const ChunkDecompressor&) = delete;
  ChunkDecompressor& operator=(const ChunkDecompressor&) = delete;
  void decompress(const std::string& compression, const std::uint8_t* in, std::size_t in_size,
                  std::size_t out_size, std::vector<std::uint8_t>& out, const std::string& file,
                  const std::string& where);

 private:
  void* lz4_ = nullptr;  // LZ4F_dctx*
};

}  // namespace sepmon::io::detail
