#pragma once
// A reader of ROS bag 2.0 files (the format of rosbag and of the RealSense SDK's recorder;
// docs/formats.md, ## RealSense bag input). Opening reads the index only (connection records,
// chunk infos and each chunk's index data records); a bag without an index (index_pos = 0,
// a recording that was not closed) is scanned chunk by chunk instead. Messages are read on
// demand; the last decompressed chunk is kept, so reading in file order decompresses each
// chunk once. Chunk compression: none, bz2, lz4 (frame format, as roslz4 writes it).
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "sepmon/io/bag_compression_fwd.hpp"

namespace sepmon::io {

struct BagConnection {
  std::uint32_t id = 0;
  std::string topic;
  std::string type;  // e.g. "sensor_msgs/Image"
  std::string md5sum;
  std::string message_definition;
};

/// Where one message is: its connection, record time and place inside a chunk.
struct BagMessageRef {
  std::uint32_t conn = 0;
  std::uint64_t time_ns = 0;  // record time (bag clock), ns
  std::uint32_t chunk = 0;    // index into the bag's chunks
  std::uint32_t offset = 0;   // byte offset of the message record in the uncompressed chunk
};

/// A message's serialised bytes; valid until the next read() on the same reader.
struct BagMessageView {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

class BagReader {
 public:
  /// Opens and indexes `path`. Throws sepmon::InputError naming the file, the byte offset and
  /// the record (op) on anything malformed: not a bag 2.0 file, a truncated file, a missing
  /// header field, an unknown compression, a chunk that does not decompress.
  explicit BagReader(const std::string& path);
  ~BagReader();
  BagReader(BagReader&&) noexcept;
  BagReader& operator=(BagReader&&) noexcept;

  const std::string& path() const { return path_; }
  const std::vector<BagConnection>& connections() const { return connections_; }
  std::size_t numChunks() const { return chunks_.size(); }
  /// Topics of the bag (sorted, unique).
  std::vector<std::string> topics() const;
  /// The message type on `topic` ("" when the bag has no such topic).
  std::string topicType(const std::string& topic) const;
  /// Messages on `topic` (all its connections) in record-time order (ties: file order).
  std::vector<BagMessageRef> messages(const std::string& topic) const;
  /// The serialised message `ref` (decompresses its chunk unless it is the cached one).
  BagMessageView read(const BagMessageRef& ref);

 private:
  struct Chunk {
    std::uint64_t data_pos = 0;  // file offset of the chunk's data
    std::uint32_t data_size = 0;
    std::uint32_t size = 0;  // uncompressed
    std::string compression;
    std::uint64_t record_pos = 0;
  };
  void readIndexed(std::uint64_t index_pos, std::uint32_t conn_count, std::uint32_t chunk_count);
  void scanUnindexed(std::uint64_t first_record);
  void addConnection(const BagConnection& connection, std::uint64_t at);
  void loadChunk(std::uint32_t chunk);

  std::string path_;
  std::ifstream in_;
  std::uint64_t file_size_ = 0;
  std::vector<BagConnection> connections_;
  std::vector<Chunk> chunks_;
  std::vector<std::vector<BagMessageRef>> messages_;  // per entry of connections_
  std::unique_ptr<detail::ChunkDecompressor> decompressor_;
  std::vector<std::uint8_t> compressed_, chunk_data_;
  long cached_chunk_ = -1;
};

}  // namespace sepmon::io
