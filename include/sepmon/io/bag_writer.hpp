#pragma once
// A writer of ROS bag 2.0 files (docs/formats.md, ## RealSense bag input): the version line,
// a 4096-byte bag header record, chunks (none / bz2 / lz4) each followed by its index data
// records, then the connection records and chunk info records of the index. Used by the tests
// to write RealSense-layout bags, and by anyone who wants to give sepmon data as a bag.
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace sepmon::io {

enum class BagCompression { kNone, kBz2, kLz4 };

/// Parses "none" | "bz2" | "lz4"; std::invalid_argument otherwise.
BagCompression bagCompressionFromString(const std::string& name);

class BagWriter {
 public:
  /// Creates `path` (truncating it). A chunk is closed once its uncompressed size reaches
  /// `chunk_threshold` bytes (rosbag's default is 768 KiB). Throws std::runtime_error when the
  /// file cannot be created.
  explicit BagWriter(const std::string& path, BagCompression compression = BagCompression::kNone,
                     std::size_t chunk_threshold = 768 * 1024);
  /// Closes the bag (finishes the index) if close() was not called; never throws.
  ~BagWriter();
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  /// A new connection (topic + message type); returns its id.
  std::uint32_t addConnection(const std::string& topic, const std::string& type,
                              const std::string& md5sum, const std::string& definition);
  /// Appends a message of connection `conn` recorded at `time_ns` (ns since the epoch of the
  /// bag's clock); `data` is the ROS 1 serialisation of the message.
  void write(std::uint32_t conn, std::uint64_t time_ns, const std::vector<std::uint8_t>& data);
  /// Writes the last chunk and the index, and rewrites the bag header. Idempotent.
  void close();

 private:
  struct Connection {
    std::string topic, type, md5sum, definition;
    bool in_chunk = false;  // its connection record is already in the open chunk
  };
  struct ChunkInfo {
    std::uint64_t position = 0, start_ns = 0, end_ns = 0;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> counts;  // conn, messages
  };
  void writeRecord(const std::vector<std::uint8_t>& header, const std::uint8_t* data,
                   std::size_t size);
  void appendConnectionRecord(std::vector<std::uint8_t>& out, std::uint32_t id) const;
  void flushChunk();

  std::string path_;
  std::ofstream out_;
  BagCompression compression_;
  std::size_t threshold_;
  std::vector<Connection> connections_;
  std::vector<ChunkInfo> chunks_;
  std::vector<std::uint8_t> chunk_;  // uncompressed records of the open chunk
  std::vector<std::vector<std::pair<std::uint64_t, std::uint32_t>>> chunk_index_;  // per conn
  std::uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  bool closed_ = false;
};

}  // namespace sepmon::io
