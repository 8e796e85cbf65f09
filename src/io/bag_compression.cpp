// Chunk codecs of ROS bag 2.0: bz2 through libbz2, lz4 through liblz4's frame API.
#include "bag_compression.hpp"

#include <bzlib.h>
#include <lz4frame.h>

#include <stdexcept>

#include "sepmon/common/error.hpp"

namespace sepmon::io {

BagCompression bagCompressionFromString(const std::string& name) {
  if (name == "none") return BagCompression::kNone;
  if (name == "bz2") return BagCompression::kBz2;
  if (name == "lz4") return BagCompression::kLz4;
  throw std::invalid_argument("unknown bag compression '" + name + "' (none, bz2, lz4)");
}

namespace detail {

const char* compressionName(BagCompression compression) {
  switch (compression) {
    case BagCompression::kBz2:
      return "bz2";
    case BagCompression::kLz4:
      return "lz4";
    case BagCompression::kNone:
      break;
  }
  return "none";
}

void compressChunk(BagCompression compression, const std::vector<std::uint8_t>& in,
                   std::vector<std::uint8_t>& out) {
  switch (compression) {
    case BagCompression::kNone:
      out = in;
      return;
    case BagCompression::kBz2: {
      // libbz2's documented bound: 1 % larger than the input plus 600 bytes.
      unsigned int size = static_cast<unsigned int>(in.size() + in.size() / 100 + 600);
      out.resize(size);
      const int rc =
          BZ2_bzBuffToBuffCompress(reinterpret_cast<char*>(out.data()), &size,
                                   const_cast<char*>(reinterpret_cast<const char*>(in.data())),
                                   static_cast<unsigned int>(in.size()), 9, 0, 0);
      if (rc != BZ_OK) throw std::runtime_error("bz2 compression failed: " + std::to_string(rc));
      out.resize(size);
      return;
    }
    case BagCompression::kLz4: {
      // What roslz4 accepts: independent blocks, a content checksum, no block checksum, no
      // content size, block size 1 MiB (rosbag's choice, id 6).
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.blockSizeID = LZ4F_max1MB;
      prefs.frameInfo.blockMode = LZ4F_blockIndependent;
      prefs.frameInfo.contentChecksumFlag = LZ4F_contentChecksumEnabled;
      prefs.frameInfo.blockChecksumFlag = LZ4F_noBlockChecksum;
      prefs.frameInfo.contentSize = 0;
      out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
      const std::size_t n =
          LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
      if (LZ4F_isError(n))
        throw std::runtime_error(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
      out.resize(n);
      return;
    }
  }
}

ChunkDecompressor::ChunkDecompressor() {
  LZ4F_dctx* ctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)))
    throw std::runtime_error("cannot create an lz4 decompression context");
  lz4_ = ctx;
}

ChunkDecompressor::~ChunkDecompressor() {
  LZ4F_freeDecompressionContext(static_cast<LZ4F_dctx*>(lz4_));
}

void ChunkDecompressor::decompress(const std::string& compression, const std::uint8_t* in,
                                   std::size_t in_size, std::size_t out_size,
                                   std::vector<std::uint8_t>& out, const std::string& file,
                                   const std::string& where) {
  out.resize(out_size);
  if (compression == "none") {
    if (in_size != out_size)
      throw InputError(where + ": uncompressed chunk holds " + std::to_string(in_size) +
                           " bytes, its header says " + std::to_string(out_size),
                       file, -1, "size");
    std::copy(in, in + in_size, out.begin());
    return;
  }
  if (compression == "bz2") {
    unsigned int size = static_cast<unsigned int>(out_size);
    const int rc = BZ2_bzBuffToBuffDecompress(reinterpret_cast<char*>(out.data()), &size,
                                              const_cast<char*>(reinterpret_cast<const char*>(in)),
                                              static_cast<unsigned int>(in_size), 0, 0);
    if (rc != BZ_OK || size != out_size)
      throw InputError(where + ": bz2 data does not decompress to the " + std::to_string(out_size) +
                           " bytes of its header (libbz2 code " + std::to_string(rc) + ")",
                       file, -1, "compression");
    return;
  }
  if (compression == "lz4") {
    auto* ctx = static_cast<LZ4F_dctx*>(lz4_);
    LZ4F_resetDecompressionContext(ctx);
    std::size_t in_pos = 0, out_pos = 0, rc = 1;
    while (rc != 0 && in_pos < in_size) {
      std::size_t src = in_size - in_pos, dst = out_size - out_pos;
      rc = LZ4F_decompress(ctx, out.data() + out_pos, &dst, in + in_pos, &src, nullptr);
      if (LZ4F_isError(rc))
        throw InputError(
            where + ": lz4 frame does not decompress (" + std::string(LZ4F_getErrorName(rc)) + ")",
            file, -1, "compression");
      in_pos += src;
      out_pos += dst;
      if (src == 0 && dst == 0) break;  // no progress: output full or input exhausted
    }
    if (rc != 0 || out_pos != out_size)
      throw InputError(where + ": lz4 frame gives " + std::to_string(out_pos) +
                           " bytes, its header says " + std::to_string(out_size) +
                           (rc != 0 ? " (frame incomplete)" : ""),
                       file, -1, "compression");
    return;
  }
  throw InputError(where + ": unknown chunk compression '" + compression + "' (none, bz2, lz4)",
                   file, -1, "compression");
}

}  // namespace detail
}  // namespace sepmon::io
