// ROS bag 2.0 writer (layout: ros_comm tools/rosbag FORMATS, ROS wiki Bags/Format/2.0).
#include "sepmon/io/bag_writer.hpp"

#include <stdexcept>

#include "bag_compression.hpp"
#include "bag_records.hpp"

namespace sepmon::io {

using namespace detail;

BagWriter::BagWriter(const std::string& path, BagCompression compression,
                     std::size_t chunk_threshold)
    : path_(path), compression_(compression), threshold_(chunk_threshold) {
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error(path + ": cannot create the bag file");
  out_.write(kBagMagic, kBagMagicSize);
  // Placeholder bag header; close() rewrites it with the index position and counts.
  const std::vector<std::uint8_t> pad(kBagHeaderRecordSize, ' ');
  out_.write(reinterpret_cast<const char*>(pad.data()), static_cast<std::streamsize>(pad.size()));
}

BagWriter::~BagWriter() {
  try {
    close();
  } catch (...) {  // a destructor must not throw; close() explicitly to see errors
  }
}

std::uint32_t BagWriter::addConnection(const std::string& topic, const std::string& type,
                                       const std::string& md5sum, const std::string& definition) {
  if (closed_) throw std::logic_error(path_ + ": bag already closed");
  connections_.push_back({topic, type, md5sum, definition, false});
  chunk_index_.emplace_back();
  return static_cast<std::uint32_t>(connections_.size() - 1);
}

void BagWriter::appendConnectionRecord(std::vector<std::uint8_t>& out, std::uint32_t id) const {
  const Connection& c = connections_[id];
  HeaderBuilder header;
  header.op(kOpConnection).u32("conn", id).str("topic", c.topic);
  HeaderBuilder data;
  data.str("topic", c.topic).str("type", c.type).str("md5sum", c.md5sum);
  data.str("message_definition", c.definition);
  appendRecord(out, header.bytes(), data.bytes().data(), data.bytes().size());
}

void BagWriter::write(std::uint32_t conn, std::uint64_t time_ns,
                      const std::vector<std::uint8_t>& data) {
  if (closed_) throw std::logic_error(path_ + ": bag already closed");
  if (conn >= connections_.size()) throw std::invalid_argument(path_ + ": unknown connection");
  if (!connections_[conn].in_chunk) {
    appendConnectionRecord(chunk_, conn);
    connections_[conn].in_chunk = true;
  }
  bool first = true;
  for (const auto& idx : chunk_index_) first = first && idx.empty();
  if (first) chunk_start_ns_ = chunk_end_ns_ = time_ns;
  chunk_start_ns_ = std::min(chunk_start_ns_, time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, time_ns);
  chunk_index_[conn].emplace_back(time_ns, static_cast<std::uint32_t>(chunk_.size()));
  HeaderBuilder header;
  header.op(kOpMessage).u32("conn", conn).time("time", time_ns);
  appendRecord(chunk_, header.bytes(), data.data(), data.size());
  if (chunk_.size() >= threshold_) flushChunk();
}

void BagWriter::writeRecord(const std::vector<std::uint8_t>& header, const std::uint8_t* data,
                            std::size_t size) {
  std::vector<std::uint8_t> record;
  appendRecord(record, header, data, size);
  out_.write(reinterpret_cast<const char*>(record.data()),
             static_cast<std::streamsize>(record.size()));
}

void BagWriter::flushChunk() {
  if (chunk_.empty()) return;
  ChunkInfo info;
  info.position = static_cast<std::uint64_t>(out_.tellp());
  info.start_ns = chunk_start_ns_;
  info.end_ns = chunk_end_ns_;
  std::vector<std::uint8_t> packed;
  compressChunk(compression_, chunk_, packed);
  HeaderBuilder header;
  header.op(kOpChunk)
      .str("compression", compressionName(compression_))
      .u32("size", static_cast<std::uint32_t>(chunk_.size()));
  writeRecord(header.bytes(), packed.data(), packed.size());
  for (std::uint32_t c = 0; c < connections_.size(); ++c) {
    auto& idx = chunk_index_[c];
    connections_[c].in_chunk = false;
    if (idx.empty()) continue;
    HeaderBuilder ih;
    ih.op(kOpIndex).u32("ver", 1).u32("conn", c).u32("count",
                                                     static_cast<std::uint32_t>(idx.size()));
    std::vector<std::uint8_t> entries;
    for (const auto& [t, offset] : idx) {
      appendTimeNs(entries, t);
      appendU32(entries, offset);
    }
    writeRecord(ih.bytes(), entries.data(), entries.size());
    info.counts.emplace_back(c, static_cast<std::uint32_t>(idx.size()));
    idx.clear();
  }
  chunks_.push_back(std::move(info));
  chunk_.clear();
}

void BagWriter::close() {
  if (closed_) return;
  closed_ = true;
  flushChunk();
  const auto index_pos = static_cast<std::uint64_t>(out_.tellp());
  std::vector<std::uint8_t> index;
  for (std::uint32_t c = 0; c < connections_.size(); ++c) appendConnectionRecord(index, c);
  for (const ChunkInfo& info : chunks_) {
    HeaderBuilder h;
    h.op(kOpChunkInfo)
        .u32("ver", 1)
        .u64("chunk_pos", info.position)
        .time("start_time", info.start_ns)
        .time("end_time", info.end_ns)
        .u32("count", static_cast<std::uint32_t>(info.counts.size()));
    std::vector<std::uint8_t> data;
    for (const auto& [conn, count] : info.counts) {
      appendU32(data, conn);
      appendU32(data, count);
    }
    appendRecord(index, h.bytes(), data.data(), data.size());
  }
  out_.write(reinterpret_cast<const char*>(index.data()),
             static_cast<std::streamsize>(index.size()));
  HeaderBuilder h;
  h.op(kOpBagHeader)
      .u64("index_pos", index_pos)
      .u32("conn_count", static_cast<std::uint32_t>(connections_.size()))
      .u32("chunk_count", static_cast<std::uint32_t>(chunks_.size()));
  const std::size_t pad = kBagHeaderRecordSize - 8 - h.bytes().size();
  const std::vector<std::uint8_t> spaces(pad, ' ');
  out_.seekp(static_cast<std::streamoff>(kBagMagicSize));
  writeRecord(h.bytes(), spaces.data(), spaces.size());
  out_.flush();
  if (!out_) throw std::runtime_error(path_ + ": writing the bag failed");
  out_.close();
}

}  // namespace sepmon::io
