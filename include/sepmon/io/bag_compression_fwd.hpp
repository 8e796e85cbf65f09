#pragma once
// Forward declaration of the chunk decompressor kept by BagReader (src/io/bag_compression.hpp).
#include <memory>

namespace sepmon::io::detail {
class ChunkDecompressor;
}  // namespace sepmon::io::detail
