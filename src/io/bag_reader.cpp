// ROS bag 2.0 reader (layout: ros_comm tools/rosbag FORMATS, ROS wiki Bags/Format/2.0).
#include "sepmon/io/bag_reader.hpp"

#include <algorithm>
#include <set>

#include "bag_compression.hpp"
#include "bag_records.hpp"
#include "sepmon/common/error.hpp"

namespace sepmon::io {

using namespace detail;

namespace {

/// One record located in a buffer or file: its parsed header and where its data is.
struct Record {
  std::uint64_t pos = 0;  // byte offset of the record (file, or uncompressed chunk)
  int op = -1;
  RecordHeader header;
  std::uint64_t data_pos = 0;
  std::uint32_t data_size = 0;
  std::uint64_t end() const { return data_pos + data_size; }
};

std::string at(const Record& r, const char* where = "byte ") {
  return std::string(opName(r.op)) + " record at " + where + std::to_string(r.pos);
}

/// Parses header bytes into fields; `what` locates the record for errors.
void parseHeader(const std::uint8_t* p, std::size_t n, Record& r, const std::string& file,
                 const std::string& what) {
  r.header.fields.clear();
  std::size_t i = 0;
  while (i < n) {
    if (n - i < 4)
      throw InputError(what + ": header field length runs past the header's end", file, -1,
                       "header");
    const std::uint32_t len = loadU32(p + i);
    i += 4;
    if (len > n - i)
      throw InputError(
          what + ": header field of " + std::to_string(len) + " bytes runs past the header's end",
          file, -1, "header");
    const char* f = reinterpret_cast<const char*>(p + i);
    const char* eq = static_cast<const char*>(std::memchr(f, '=', len));
    if (!eq) throw InputError(what + ": header field without '='", file, -1, "header");
    r.header.fields.emplace_back(std::string(f, eq), std::string(eq + 1, f + len));
    i += len;
  }
  const std::string* op = r.header.find("op");
  if (!op || op->size() != 1) throw InputError(what + ": no one-byte 'op' field", file, -1, "op");
  r.op = static_cast<std::uint8_t>((*op)[0]);
}

const std::string& field(const Record& r, const char* name, std::size_t size,
                         const std::string& file, const char* where = "byte ") {
  const std::string* v = r.header.find(name);
  if (!v) throw InputError(at(r, where) + ": missing header field", file, -1, name);
  if (size > 0 && v->size() != size)
    throw InputError(at(r, where) + ": header field has " + std::to_string(v->size()) +
                         " bytes, expected " + std::to_string(size),
                     file, -1, name);
  return *v;
}
const std::uint8_t* bytesOf(const std::string& s) {
  return reinterpret_cast<const std::uint8_t*>(s.data());
}
std::uint32_t u32Field(const Record& r, const char* name, const std::string& file,
                       const char* where = "byte ") {
  return loadU32(bytesOf(field(r, name, 4, file, where)));
}
std::uint64_t u64Field(const Record& r, const char* name, const std::string& file) {
  return loadU64(bytesOf(field(r, name, 8, file)));
}
std::uint64_t timeField(const Record& r, const char* name, const std::string& file,
                        const char* where = "byte ") {
  return loadTimeNs(bytesOf(field(r, name, 8, file, where)));
}

/// Parses a record inside a memory buffer (an uncompressed chunk).
Record recordInBuffer(const std::vector<std::uint8_t>& buf, std::size_t pos,
                      const std::string& file, const std::string& chunk_what) {
  Record r;
  r.pos = pos;
  const std::string what = chunk_what + ", record at offset " + std::to_string(pos);
  if (buf.size() < 4 || pos > buf.size() - 4)
    throw InputError(what + ": runs past the chunk's end", file, -1, "header_len");
  const std::uint32_t hlen = loadU32(buf.data() + pos);
  if (hlen > buf.size() - pos - 4 || buf.size() - pos - 4 - hlen < 4)
    throw InputError(what + ": header runs past the chunk's end", file, -1, "header_len");
  parseHeader(buf.data() + pos + 4, hlen, r, file, what);
  r.data_size = loadU32(buf.data() + pos + 4 + hlen);
  r.data_pos = pos + 8 + hlen;
  if (r.data_size > buf.size() - r.data_pos)
    throw InputError(what + ": data runs past the chunk's end", file, -1, "data_len");
  return r;
}

BagConnection parseConnection(const Record& r, const std::uint8_t* data, const std::string& file,
                              const char* where) {
  BagConnection c;
  c.id = u32Field(r, "conn", file, where);
  Record inner;
  inner.pos = r.pos;
  // The data is a header-style field list without an op; give it one for the parser.
  std::vector<std::uint8_t> fields(data, data + r.data_size);
  HeaderBuilder op;
  op.op(kOpConnection);
  fields.insert(fields.end(), op.bytes().begin(), op.bytes().end());
  parseHeader(fields.data(), fields.size(), inner, file, at(r, where) + " (connection header)");
  const std::string* topic = r.header.find("topic");
  const std::string* type = inner.header.find("type");
  if (!topic) topic = inner.header.find("topic");
  if (!topic) throw InputError(at(r, where) + ": no topic", file, -1, "topic");
  if (!type) throw InputError(at(r, where) + ": no message type", file, -1, "type");
  c.topic = *topic;
  c.type = *type;
  if (const std::string* md5 = inner.header.find("md5sum")) c.md5sum = *md5;
  if (const std::string* def = inner.header.find("message_definition")) c.message_definition = *def;
  return c;
}

}  // namespace

// Reads a record at file offset `pos`; the data is read into `data` when it is non-null.
static Record fileRecord(std::ifstream& in, std::uint64_t file_size, std::uint64_t pos,
                         const std::string& file, std::vector<std::uint8_t>* data) {
  Record r;
  r.pos = pos;
  const std::string what = "record at byte " + std::to_string(pos);
  auto truncated = [&](const std::string& part, std::uint64_t need) {
    return InputError("truncated bag: the " + what + " needs " + part + " up to byte " +
                          std::to_string(need) + " but the file ends at byte " +
                          std::to_string(file_size),
                      file, -1, "record");
  };
  if (pos + 4 > file_size) throw truncated("its header length", pos + 4);
  std::uint8_t len4[4];
  in.seekg(static_cast<std::streamoff>(pos));
  in.read(reinterpret_cast<char*>(len4), 4);
  const std::uint32_t hlen = loadU32(len4);
  if (pos + 8 + hlen > file_size) throw truncated("its header", pos + 8 + hlen);
  std::vector<std::uint8_t> header(hlen + 4);
  in.read(reinterpret_cast<char*>(header.data()), static_cast<std::streamsize>(header.size()));
  if (!in) throw InputError("read error at byte " + std::to_string(pos), file, -1, "record");
  parseHeader(header.data(), hlen, r, file, what);
  r.data_size = loadU32(header.data() + hlen);
  r.data_pos = pos + 8 + hlen;
  if (r.end() > file_size)
    throw truncated(std::string("its data (") + opName(r.op) + " record)", r.end());
  if (data) {
    data->resize(r.data_size);
    in.read(reinterpret_cast<char*>(data->data()), r.data_size);
    if (!in) throw InputError("read error at byte " + std::to_string(pos), file, -1, "record");
  }
  return r;
}

BagReader::BagReader(const std::string& path)
    : path_(path), decompressor_(std::make_unique<ChunkDecompressor>()) {
  in_.open(path, std::ios::binary | std::ios::ate);
  if (!in_) throw InputError("cannot open the bag", path);
  file_size_ = static_cast<std::uint64_t>(in_.tellg());
  in_.seekg(0);
  char magic[kBagMagicSize] = {};
  in_.read(magic, kBagMagicSize);
  if (!in_ || std::string(magic, kBagMagicSize) != kBagMagic)
    throw InputError("not a ROS bag 2.0 file (it must start with '#ROSBAG V2.0')", path, -1,
                     "version");
  Record h = fileRecord(in_, file_size_, kBagMagicSize, path, nullptr);
  if (h.op != kOpBagHeader)
    throw InputError(at(h) + ": expected the bag header record", path, -1, "op");
  const std::uint64_t index_pos = u64Field(h, "index_pos", path);
  const std::uint32_t conn_count = u32Field(h, "conn_count", path);
  const std::uint32_t chunk_count = u32Field(h, "chunk_count", path);
  if (index_pos == 0)
    scanUnindexed(h.end());
  else
    readIndexed(index_pos, conn_count, chunk_count);
  for (auto& list : messages_)
    std::stable_sort(list.begin(), list.end(), [](const BagMessageRef& a, const BagMessageRef& b) {
      return a.time_ns < b.time_ns;
    });
}

BagReader::~BagReader() = default;
BagReader::BagReader(BagReader&&) noexcept = default;
BagReader& BagReader::operator=(BagReader&&) noexcept = default;

void BagReader::addConnection(const BagConnection& connection, std::uint64_t pos) {
  for (const BagConnection& c : connections_)
    if (c.id == connection.id) {
      if (c.topic != connection.topic)
        throw InputError("connection " + std::to_string(c.id) + " at byte " + std::to_string(pos) +
                             " redefines topic '" + c.topic + "' as '" + connection.topic + "'",
                         path_, -1, "conn");
      return;
    }
  connections_.push_back(connection);
  messages_.emplace_back();
}

void BagReader::readIndexed(std::uint64_t index_pos, std::uint32_t conn_count,
                            std::uint32_t chunk_count) {
  if (index_pos > file_size_)
    throw InputError("truncated bag: the bag header puts the index at byte " +
                         std::to_string(index_pos) + " but the file ends at byte " +
                         std::to_string(file_size_),
                     path_, -1, "index_pos");
  struct Info {
    std::uint64_t chunk_pos;
    std::uint32_t count;
    std::uint64_t at;
  };
  std::vector<Info> infos;
  std::vector<std::uint8_t> data;
  for (std::uint64_t pos = index_pos; pos < file_size_;) {
    const Record r = fileRecord(in_, file_size_, pos, path_, &data);
    if (r.op == kOpConnection) {
      addConnection(parseConnection(r, data.data(), path_, "byte "), r.pos);
    } else if (r.op == kOpChunkInfo) {
      const std::uint32_t count = u32Field(r, "count", path_);
      if (data.size() < std::size_t{8} * count)
        throw InputError(at(r) + ": data shorter than its count", path_, -1, "count");
      infos.push_back({u64Field(r, "chunk_pos", path_), count, r.pos});
    } else {
      throw InputError(at(r) + ": unexpected record in the index section", path_, -1, "op");
    }
    pos = r.end();
  }
  if (connections_.size() != conn_count || infos.size() != chunk_count)
    throw InputError("the index holds " + std::to_string(connections_.size()) +
                         " connections and " + std::to_string(infos.size()) +
                         " chunk infos, the bag header says " + std::to_string(conn_count) +
                         " and " + std::to_string(chunk_count),
                     path_, -1, "index");
  std::sort(infos.begin(), infos.end(),
            [](const Info& a, const Info& b) { return a.chunk_pos < b.chunk_pos; });
  for (const Info& info : infos) {
    const Record c = fileRecord(in_, file_size_, info.chunk_pos, path_, nullptr);
    if (c.op != kOpChunk)
      throw InputError("chunk info at byte " + std::to_string(info.at) + " points to a " +
                           opName(c.op) + " record at byte " + std::to_string(c.pos),
                       path_, -1, "chunk_pos");
    Chunk chunk;
    chunk.record_pos = c.pos;
    chunk.data_pos = c.data_pos;
    chunk.data_size = c.data_size;
    chunk.size = u32Field(c, "size", path_);
    chunk.compression = field(c, "compression", 0, path_);
    const auto chunk_id = static_cast<std::uint32_t>(chunks_.size());
    chunks_.push_back(chunk);
    std::uint64_t pos = c.end();
    for (std::uint32_t k = 0; k < info.count; ++k) {
      const Record ix = fileRecord(in_, file_size_, pos, path_, &data);
      if (ix.op != kOpIndex)
        throw InputError(
            at(ix) + ": expected the index data of the chunk at byte " + std::to_string(c.pos),
            path_, -1, "op");
      const std::uint32_t conn = u32Field(ix, "conn", path_);
      const std::uint32_t count = u32Field(ix, "count", path_);
      if (data.size() < std::size_t{12} * count)
        throw InputError(at(ix) + ": data shorter than its count", path_, -1, "count");
      std::size_t slot = connections_.size();
      for (std::size_t s = 0; s < connections_.size(); ++s)
        if (connections_[s].id == conn) slot = s;
      if (slot == connections_.size())
        throw InputError(at(ix) + ": unknown connection " + std::to_string(conn), path_, -1,
                         "conn");
      for (std::uint32_t m = 0; m < count; ++m) {
        const std::uint8_t* e = data.data() + 12 * m;
        const std::uint32_t offset = loadU32(e + 8);
        if (offset >= chunk.size)
          throw InputError(at(ix) + ": message offset " + std::to_string(offset) +
                               " lies outside its chunk of " + std::to_string(chunk.size) +
                               " bytes",
                           path_, -1, "offset");
        messages_[slot].push_back({conn, loadTimeNs(e), chunk_id, offset});
      }
      pos = ix.end();
    }
  }
}

void BagReader::scanUnindexed(std::uint64_t first_record) {
  std::vector<std::uint8_t> data;
  for (std::uint64_t pos = first_record; pos < file_size_;) {
    const Record r = fileRecord(in_, file_size_, pos, path_, &data);
    pos = r.end();
    if (r.op == kOpConnection) {
      addConnection(parseConnection(r, data.data(), path_, "byte "), r.pos);
      continue;
    }
    if (r.op != kOpChunk) continue;  // index data, chunk infos: rebuilt here
    Chunk chunk;
    chunk.record_pos = r.pos;
    chunk.data_pos = r.data_pos;
    chunk.data_size = r.data_size;
    chunk.size = u32Field(r, "size", path_);
    chunk.compression = field(r, "compression", 0, path_);
    const auto chunk_id = static_cast<std::uint32_t>(chunks_.size());
    chunks_.push_back(chunk);
    const std::string what = "chunk at byte " + std::to_string(r.pos);
    decompressor_->decompress(chunk.compression, data.data(), data.size(), chunk.size, chunk_data_,
                              path_, what);
    cached_chunk_ = chunk_id;
    for (std::size_t p = 0; p < chunk_data_.size();) {
      const Record m = recordInBuffer(chunk_data_, p, path_, what);
      if (m.op == kOpConnection) {
        addConnection(parseConnection(m, chunk_data_.data() + m.data_pos, path_, "offset "), r.pos);
      } else if (m.op == kOpMessage) {
        const std::uint32_t conn = u32Field(m, "conn", path_, "offset ");
        std::size_t slot = connections_.size();
        for (std::size_t s = 0; s < connections_.size(); ++s)
          if (connections_[s].id == conn) slot = s;
        if (slot == connections_.size())
          throw InputError(what + ": message of unknown connection " + std::to_string(conn), path_,
                           -1, "conn");
        messages_[slot].push_back({conn, timeField(m, "time", path_, "offset "), chunk_id,
                                   static_cast<std::uint32_t>(p)});
      }
      p = m.end();
    }
  }
}

std::vector<std::string> BagReader::topics() const {
  std::set<std::string> names;
  for (const BagConnection& c : connections_) names.insert(c.topic);
  return {names.begin(), names.end()};
}

std::string BagReader::topicType(const std::string& topic) const {
  for (const BagConnection& c : connections_)
    if (c.topic == topic) return c.type;
  return "";
}

std::vector<BagMessageRef> BagReader::messages(const std::string& topic) const {
  std::vector<BagMessageRef> out;
  for (std::size_t s = 0; s < connections_.size(); ++s)
    if (connections_[s].topic == topic)
      out.insert(out.end(), messages_[s].begin(), messages_[s].end());
  std::stable_sort(out.begin(), out.end(), [](const BagMessageRef& a, const BagMessageRef& b) {
    if (a.time_ns != b.time_ns) return a.time_ns < b.time_ns;
    return a.chunk != b.chunk ? a.chunk < b.chunk : a.offset < b.offset;
  });
  return out;
}

void BagReader::loadChunk(std::uint32_t id) {
  if (cached_chunk_ == static_cast<long>(id)) return;
  const Chunk& chunk = chunks_.at(id);
  compressed_.resize(chunk.data_size);
  in_.clear();
  in_.seekg(static_cast<std::streamoff>(chunk.data_pos));
  in_.read(reinterpret_cast<char*>(compressed_.data()), chunk.data_size);
  if (!in_)
    throw InputError("read error in the chunk at byte " + std::to_string(chunk.record_pos), path_,
                     -1, "chunk");
  cached_chunk_ = -1;
  decompressor_->decompress(chunk.compression, compressed_.data(), compressed_.size(), chunk.size,
                            chunk_data_, path_,
                            "chunk at byte " + std::to_string(chunk.record_pos));
  cached_chunk_ = id;
}

BagMessageView BagReader::read(const BagMessageRef& ref) {
  loadChunk(ref.chunk);
  const std::string what = "chunk at byte " + std::to_string(chunks_[ref.chunk].record_pos);
  const Record m = recordInBuffer(chunk_data_, ref.offset, path_, what);
  if (m.op != kOpMessage)
    throw InputError(what + ": the index points to a " + opName(m.op) + " record at offset " +
                         std::to_string(ref.offset),
                     path_, -1, "offset");
  return {chunk_data_.data() + m.data_pos, m.data_size};
}

}  // namespace sepmon::io
