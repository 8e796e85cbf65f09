#pragma once
// The PCD format as sepmon reads it, without PCL (internal to perception/): the header's
// fields and the body's layout (PCD v0.7, pointclouds.org "The PCD (Point Cloud Data) file
// format"), the body decoders for ascii, binary and binary_compressed (LZF, field by field).
// PCL 1.13's reader crashed, over-allocated or wrote out of bounds on malformed files under
// fuzzing (issue 9), so every byte of a file is checked here against what the header says.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sepmon/perception/pcd_reader.hpp"

namespace sepmon::perception::pcd {

struct Field {
  std::string name;
  int size = 4;     // bytes per element: 1, 2, 4 or 8
  char type = 'F';  // F (float), I (signed), U (unsigned)
  long count = 1;   // elements
  long bytes() const { return size * count; }
};

struct Layout {
  PcdHeader header;
  std::vector<Field> fields;
  long point_bytes = 0;            // sum of the fields' bytes
  long body_bytes = 0;             // POINTS x point_bytes (uncompressed)
  std::streamoff body_offset = 0;  // first byte after the DATA line
  long file_bytes = 0;
};

/// Parses and checks the header of `path`; throws sepmon::InputError naming the file and field.
Layout readLayout(const std::string& path);

/// The x, y, z values of every point into `out` (organised files keep their layout with NaN
/// for non-finite points, unorganised ones drop them). Throws sepmon::InputError naming the
/// file on a body that does not match the layout (short, malformed, bad compressed data).
void readBody(const std::string& path, const Layout& layout, PointCloud& out,
              std::uint8_t camera_index);

/// LZF decompression (the format PCL's binary_compressed uses, after liblzf): exactly
/// `out_size` bytes from `in`. Returns false on corrupt data (a reference before the start,
/// a run beyond either buffer) or when the data does not fill `out_size` bytes exactly.
bool lzfDecompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                   std::size_t out_size);

}  // namespace sepmon::perception::pcd
