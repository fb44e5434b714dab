// trustfly::mcap::Reader: files of the Writer read back (every compression, summary and scan),
// log-time order across chunks, files cut at every kind of offset (a killed writer), corrupted
// CRCs and lengths named by their offset, random corruption read without a crash (the unit
// tests also run under ASan + UBSan), and hand-built files with messages outside chunks.
#include "mcap_parser.hpp"
#include "test_files.hpp"
#include "trustfly/mcap/reader.hpp"
#include "trustfly/mcap/writer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <vector>

namespace trustfly::mcap {
namespace {

using mcap_test::Bytes;

const std::map<std::string, std::string> kQos = {{kOfferedQosProfilesKey, "- history: 1\n"}};

// A message as written, to compare with what the reader returns.
struct Written {
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  Bytes data;
  std::string topic;
  std::string schema_name;
};

struct Read {
  std::vector<MessageRecord> messages;
  std::string error;
};

Read readAll(Reader& r) {
  Read out;
  MessageRecord m;
  while (r.next(m)) out.messages.push_back(m);
  out.error = r.error();
  return out;
}

void writeBytes(const std::string& path, const Bytes& b, std::size_t n) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(n));
}

bool sameMessage(const MessageRecord& got, const Written& want) {
  return got.channel_id == want.channel && got.sequence == want.sequence &&
         got.log_time_ns == want.log_time && got.publish_time_ns == want.publish_time &&
         got.data == want.data && got.topic == want.topic && got.schema_name == want.schema_name;
}

// A recording of three channels (two schemas, one channel without schema) and `count` messages
// of 0..299 bytes, log times from log_time(i), in chunks of chunk_bytes.
template <typename LogTime>
std::vector<Written> writeRecording(const std::string& path, Compression compression,
                                    std::size_t chunk_bytes, int count, LogTime log_time) {
  Writer w;
  WriterOptions o;
  o.compression = compression;
  o.chunk_size_bytes = chunk_bytes;
  EXPECT_EQ(w.open(path, o), std::nullopt);
  const std::uint16_t odom_schema =
      w.addSchema("nav_msgs/msg/Odometry", kSchemaEncodingRos2Msg, "std_msgs/Header header\n");
  const std::uint16_t clock_schema = w.addSchema("rosgraph_msgs/msg/Clock", kSchemaEncodingRos2Msg,
                                                 "builtin_interfaces/Time clock\n");
  struct Ch {
    std::uint16_t id;
    std::string topic, schema;
  };
  const std::vector<Ch> channels = {
      {w.addChannel(odom_schema, "/trustfly/odom", kMessageEncodingCdr, kQos), "/trustfly/odom",
       "nav_msgs/msg/Odometry"},
      {w.addChannel(clock_schema, "/clock", kMessageEncodingCdr, kQos), "/clock",
       "rosgraph_msgs/msg/Clock"},
      {w.addChannel(0, "/raw", kMessageEncodingCdr, kQos), "/raw", ""}};
  std::mt19937 rng(11);
  std::map<std::uint16_t, std::uint32_t> sequence;
  std::vector<Written> out;
  for (int i = 0; i < count; ++i) {
    const Ch& c = channels[static_cast<std::size_t>(i) % channels.size()];
    Written m;
    m.channel = c.id;
    m.sequence = ++sequence[c.id];
    m.log_time = log_time(i);
    m.publish_time = m.log_time + 7;
    m.data.resize(rng() % 300);
    for (auto& b : m.data) b = static_cast<std::uint8_t>(rng());
    m.topic = c.topic;
    m.schema_name = c.schema;
    EXPECT_TRUE(
        w.write(m.channel, m.sequence, m.log_time, m.publish_time, m.data.data(), m.data.size()));
    out.push_back(std::move(m));
  }
  EXPECT_EQ(w.close(), std::nullopt);
  return out;
}

// Log-time order, ties in write order: what the reader must return.
std::vector<Written> sortedByLogTime(std::vector<Written> v) {
  std::stable_sort(v.begin(), v.end(),
                   [](const Written& a, const Written& b) { return a.log_time < b.log_time; });
  return v;
}

void expectSameMessages(const std::vector<MessageRecord>& got, const std::vector<Written>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_TRUE(sameMessage(got[i], want[i]))
        << "message " << i << ": channel " << got[i].channel_id << " seq " << got[i].sequence
        << " t " << got[i].log_time_ns << ", expected channel " << want[i].channel << " seq "
        << want[i].sequence << " t " << want[i].log_time;
  }
}

class McapReaderRoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(McapReaderRoundTrip, EveryMessageReadsBackThroughSummaryAndScan) {
  // GIVEN a recording of 600 messages in many chunks, non-decreasing log times with ties
  const std::string path = testPath("round_trip.mcap");
  const auto written = writeRecording(path, GetParam(), 2048, 600,
                                      [](int i) { return 1'000'000'000ull + 1000ull * (i / 2); });
  for (const bool use_summary : {true, false}) {
    SCOPED_TRACE(use_summary ? "summary" : "scan");
    // WHEN it is read
    Reader r;
    ReaderOptions o;
    o.use_summary = use_summary;
    ASSERT_EQ(r.open(path, o), std::nullopt);
    // THEN header, schemas, channels and counts are those written
    EXPECT_EQ(r.profile(), "ros2");
    EXPECT_EQ(r.library(), "trustfly");
    EXPECT_EQ(r.summaryRead(), use_summary);
    EXPECT_FALSE(r.truncated());
    ASSERT_EQ(r.schemas().size(), 2u);
    EXPECT_EQ(r.schemas().at(1).name, "nav_msgs/msg/Odometry");
    EXPECT_EQ(r.schemas().at(1).encoding, "ros2msg");
    EXPECT_EQ(r.schemas().at(2).data, "builtin_interfaces/Time clock\n");
    ASSERT_EQ(r.channels().size(), 3u);
    EXPECT_EQ(r.channels().at(2).topic, "/clock");
    EXPECT_EQ(r.channels().at(2).schema_id, 2);
    EXPECT_EQ(r.channels().at(2).metadata, kQos);
    EXPECT_EQ(r.channels().at(3).message_count, 200u);
    EXPECT_EQ(r.messageCount(), 600u);
    ASSERT_TRUE(r.statistics().has_value());  // a scan reads on past the Data End too
    EXPECT_EQ(r.statistics()->message_count, 600u);
    // AND every message comes back in the order written (ties keep the file order)
    const Read all = readAll(r);
    EXPECT_EQ(all.error, "");
    expectSameMessages(all.messages, written);
    // AND rewind() reads them again
    r.rewind();
    EXPECT_EQ(readAll(r).messages.size(), 600u);
  }
}

INSTANTIATE_TEST_SUITE_P(AllCompressions, McapReaderRoundTrip,
                         ::testing::Values(Compression::kNone, Compression::kZstd,
                                           Compression::kLz4));

TEST(McapReader, OutOfOrderLogTimesComeBackSorted) {
  for (const Compression compression : {Compression::kZstd, Compression::kLz4}) {
    // GIVEN messages written with random log times (many ties), so every chunk spans most of
    // the recording and the chunks overlap
    const std::string path = testPath("shuffled.mcap");
    std::mt19937 rng(5);
    std::vector<std::uint64_t> times(800);
    for (auto& t : times) t = 5000 + rng() % 400;
    const auto written = writeRecording(path, compression, 1500, 800,
                                        [&](int i) { return times[static_cast<std::size_t>(i)]; });
    for (const bool use_summary : {true, false}) {
      Reader r;
      ReaderOptions o;
      o.use_summary = use_summary;
      ASSERT_EQ(r.open(path, o), std::nullopt);
      // THEN they come back sorted by log time, ties in write order
      const Read all = readAll(r);
      EXPECT_EQ(all.error, "");
      expectSameMessages(all.messages, sortedByLogTime(written));
    }
  }
}

// Where each chunk record of a closed file ends and how many messages it holds.
std::vector<std::pair<std::uint64_t, std::size_t>> chunkEnds(const Bytes& f) {
  std::vector<std::pair<std::uint64_t, std::size_t>> out;
  for (const mcap_test::Record& r : mcap_test::walk(f.data(), 8, f.size() - 8)) {
    if (r.op != 0x06) continue;
    const Bytes plain = mcap_test::decompress(mcap_test::parseChunk(r));
    std::size_t n = 0;
    for (const mcap_test::Record& inner : mcap_test::walk(plain.data(), 0, plain.size())) {
      n += inner.op == 0x05;
    }
    out.emplace_back(r.offset + r.total(), n);
  }
  return out;
}

class McapReaderCut : public ::testing::TestWithParam<Compression> {};

TEST_P(McapReaderCut, FileCutAnywhereReadsItsWholeChunksOrFailsCleanly) {
  // GIVEN a closed recording of 300 messages in ~40 chunks
  const std::string path = testPath("whole.mcap");
  const auto written = sortedByLogTime(writeRecording(
      path, GetParam(), 1024, 300, [](int i) { return 100ull * static_cast<std::uint64_t>(i); }));
  const Bytes full = mcap_test::readFile(path);
  const auto ends = chunkEnds(full);
  ASSERT_GT(ends.size(), 10u);
  const std::uint64_t header_end = 8 + 9 + 4 + 4 + 4 + 8;  // magic, Header("ros2", "trustfly")
  // WHEN it is cut at the first and last 80 offsets and 250 random ones (a killed writer)
  std::vector<std::size_t> cuts;
  for (std::size_t c = 0; c < 80; ++c) {
    cuts.push_back(c);
    cuts.push_back(full.size() - 1 - c);
  }
  std::mt19937 rng(3);
  for (int i = 0; i < 250; ++i) cuts.push_back(rng() % full.size());
  const std::string cut_path = testPath("cut.mcap");
  for (const std::size_t cut : cuts) {
    SCOPED_TRACE("cut at " + std::to_string(cut) + " of " + std::to_string(full.size()));
    writeBytes(cut_path, full, cut);
    Reader r;
    const auto error = r.open(cut_path);
    if (cut < header_end) {
      // THEN a file without its whole Header is a clear error
      ASSERT_TRUE(error.has_value());
      EXPECT_NE(error->find(cut_path), std::string::npos) << *error;
      continue;
    }
    // THEN anything longer opens, flagged truncated, with every message of its whole chunks
    ASSERT_EQ(error, std::nullopt);
    EXPECT_TRUE(r.truncated());
    EXPECT_FALSE(r.truncation().empty());
    std::size_t expected = 0;
    for (const auto& [end, n] : ends) expected += end <= cut ? n : 0;
    const Read all = readAll(r);
    EXPECT_EQ(all.error, "");
    EXPECT_EQ(r.messageCount(), all.messages.size());
    expectSameMessages(all.messages,
                       std::vector<Written>(written.begin(), written.begin() + expected));
  }
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapReaderCut,
                         ::testing::Values(Compression::kNone, Compression::kZstd));

// The offset of the n-th record with opcode op in the data section of a closed file.
std::uint64_t nthRecord(const Bytes& f, std::uint8_t op, int n) {
  for (const mcap_test::Record& r : mcap_test::walk(f.data(), 8, f.size() - 8)) {
    if (r.op == op && n-- == 0) return r.offset;
  }
  ADD_FAILURE() << "no record " << int(op) << " #" << n;
  return 0;
}

// Where the records of the uncompressed chunk at `chunk` begin in the file: its prefix,
// message_start_time, message_end_time, uncompressed_size, uncompressed_crc, compression ""
// and the records' uint64 length.
std::uint64_t recordsOf(std::uint64_t chunk) { return chunk + 9 + 8 + 8 + 8 + 4 + 4 + 8; }

// The first Message record of the uncompressed chunk at `chunk`: its offset in the records.
std::uint64_t firstMessageIn(const Bytes& f, std::uint64_t chunk) {
  for (const mcap_test::Record& r : mcap_test::walk(f.data(), 8, f.size() - 8)) {
    if (r.offset != chunk) continue;
    const mcap_test::Chunk c = mcap_test::parseChunk(r);
    for (const mcap_test::Record& inner : mcap_test::walk(c.records.data(), 0, c.records.size())) {
      if (inner.op == 0x05 && inner.length > 22) return inner.offset;
    }
  }
  ADD_FAILURE() << "no message with data in the chunk at " << chunk;
  return 0;
}

// The file offset of the first payload byte of that message.
std::uint64_t payloadByteOfFirstMessage(const Bytes& f, std::uint64_t chunk) {
  return recordsOf(chunk) + firstMessageIn(f, chunk) + 9 + 22;
}

void setU64(Bytes& f, std::uint64_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) f[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

TEST(McapReader, CorruptedChunkCrcIsAnErrorNamingTheChunk) {
  // GIVEN an uncompressed recording whose second chunk has one record byte changed
  const std::string path = testPath("crc.mcap");
  const auto written = writeRecording(path, Compression::kNone, 1024, 100,
                                      [](int i) { return 10ull * static_cast<std::uint64_t>(i); });
  Bytes f = mcap_test::readFile(path);
  const std::uint64_t chunk = nthRecord(f, 0x06, 1);
  f[payloadByteOfFirstMessage(f, chunk)] ^= 0x01;
  writeBytes(path, f, f.size());
  const std::string named = "chunk at offset " + std::to_string(chunk);
  // WHEN it is read through its summary
  Reader r;
  ASSERT_EQ(r.open(path), std::nullopt);
  const Read all = readAll(r);
  // THEN the messages of the first chunk come, then the error naming the second chunk
  EXPECT_LT(all.messages.size(), written.size());
  EXPECT_NE(all.error.find("uncompressed_crc mismatch"), std::string::npos) << all.error;
  EXPECT_NE(all.error.find(named), std::string::npos) << all.error;
  MessageRecord after;
  EXPECT_FALSE(r.next(after));  // stays failed
  // AND scanning finds it at open
  ReaderOptions scan;
  scan.use_summary = false;
  const auto error = r.open(path, scan);
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find(named), std::string::npos) << *error;
  // AND without CRC checks every message is read, one of them changed
  ReaderOptions unchecked;
  unchecked.check_crcs = false;
  ASSERT_EQ(r.open(path, unchecked), std::nullopt);
  EXPECT_EQ(readAll(r).messages.size(), written.size());
}

TEST(McapReader, CorruptedSummaryCrcIsAnErrorAtOpen) {
  // GIVEN a recording with one byte of a summary Channel record's topic changed
  const std::string path = testPath("summary_crc.mcap");
  writeRecording(path, Compression::kZstd, 1 << 20, 10, [](int i) { return i; });
  Bytes f = mcap_test::readFile(path);
  const auto records = mcap_test::walk(f.data(), 8, f.size() - 8);
  const auto data_end = std::find_if(records.begin(), records.end(),
                                     [](const mcap_test::Record& r) { return r.op == 0x0F; });
  ASSERT_NE(data_end, records.end());
  const std::uint64_t summary_start = data_end->offset + data_end->total();
  const auto channel = std::find_if(data_end, records.end(),
                                    [](const mcap_test::Record& r) { return r.op == 0x04; });
  ASSERT_NE(channel, records.end());
  f[channel->offset + 9 + 2 + 2 + 4 + 1] ^= 0x20;  // a letter of the topic
  writeBytes(path, f, f.size());
  // THEN open() fails naming the summary's offset
  Reader r;
  const auto error = r.open(path);
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("summary_crc mismatch"), std::string::npos) << *error;
  EXPECT_NE(error->find("offset " + std::to_string(summary_start)), std::string::npos) << *error;
}

TEST(McapReader, BadLengthsAreErrorsNamingTheOffset) {
  const std::string path = testPath("lengths.mcap");
  writeRecording(path, Compression::kNone, 1024, 60, [](int i) { return i; });
  const Bytes good = mcap_test::readFile(path);
  const std::uint64_t chunk = nthRecord(good, 0x06, 1);
  const std::string at = "offset " + std::to_string(chunk);
  ReaderOptions scan;
  scan.use_summary = false;
  {
    // GIVEN the second chunk's record length made huge
    Bytes f = good;
    setU64(f, chunk + 1, 1ull << 40);
    writeBytes(path, f, f.size());
    // THEN through the summary it disagrees with the chunk index, when reached
    Reader r;
    ASSERT_EQ(r.open(path), std::nullopt);
    const Read all = readAll(r);
    EXPECT_NE(all.error.find("does not match the chunk index"), std::string::npos) << all.error;
    EXPECT_NE(all.error.find(at), std::string::npos) << all.error;
    // AND a scan finds it overrunning the data section at open
    const auto error = r.open(path, scan);
    ASSERT_TRUE(error.has_value());
    EXPECT_NE(error->find("Chunk record at " + at), std::string::npos) << *error;
  }
  {
    // GIVEN a Message record's length inside the (uncompressed) chunk set below the minimum
    Bytes f = good;
    const std::uint64_t message = firstMessageIn(f, chunk);
    setU64(f, recordsOf(chunk) + message + 1, 3);
    writeBytes(path, f, f.size());
    // THEN (CRCs off, so the walk sees it) the error names the chunk and the record
    ReaderOptions unchecked;
    unchecked.check_crcs = false;
    Reader r;
    ASSERT_EQ(r.open(path, unchecked), std::nullopt);
    const Read all = readAll(r);
    EXPECT_NE(all.error.find(at + ", record at uncompressed offset " + std::to_string(message)),
              std::string::npos)
        << all.error;
  }
  {
    // GIVEN a chunk index pointing past the data section
    Bytes f = good;
    const std::uint64_t index = [&] {
      const auto records = mcap_test::walk(f.data(), 8, f.size() - 8);
      return std::find_if(records.begin(), records.end(),
                          [](const mcap_test::Record& r) { return r.op == 0x08; })
          ->offset;
    }();
    setU64(f, index + 9 + 16, f.size());  // its chunk_start_offset
    writeBytes(path, f, f.size());
    ReaderOptions unchecked;  // the summary CRC would catch it first
    unchecked.check_crcs = false;
    Reader r;
    const auto error = r.open(path, unchecked);
    ASSERT_TRUE(error.has_value());
    EXPECT_NE(error->find("Chunk Index record at offset " + std::to_string(index)),
              std::string::npos)
        << *error;
    EXPECT_NE(error->find("outside the data section"), std::string::npos) << *error;
  }
}

TEST(McapReader, RandomCorruptionNeverCrashes) {
  // GIVEN recordings in every compression with 1-4 random bytes changed, 150 times each
  std::mt19937 rng(17);
  for (const Compression compression :
       {Compression::kNone, Compression::kZstd, Compression::kLz4}) {
    const std::string path = testPath("random.mcap");
    writeRecording(path, compression, 700, 80, [](int i) { return i; });
    const Bytes good = mcap_test::readFile(path);
    const std::string bad_path = testPath("random_bad.mcap");
    for (int k = 0; k < 150; ++k) {
      Bytes f = good;
      const int changes = 1 + static_cast<int>(rng() % 4);
      for (int i = 0; i < changes; ++i) f[rng() % f.size()] = static_cast<std::uint8_t>(rng());
      writeBytes(bad_path, f, f.size());
      for (const bool use_summary : {true, false}) {
        for (const bool check_crcs : {true, false}) {
          // WHEN it is opened and read to the end
          ReaderOptions o;
          o.use_summary = use_summary;
          o.check_crcs = check_crcs;
          Reader r;
          if (const auto error = r.open(bad_path, o)) {
            // THEN either a message naming the file...
            EXPECT_NE(error->find(bad_path), std::string::npos) << *error;
            continue;
          }
          // ...or messages, then the end or an error naming the file
          const Read all = readAll(r);
          EXPECT_TRUE(all.error.empty() || all.error.find(bad_path) != std::string::npos)
              << all.error;
        }
      }
    }
  }
}

// ---- hand-built files --------------------------------------------------------------------------
void putLe(Bytes& b, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putString(Bytes& b, const std::string& s) {
  putLe(b, s.size(), 4);
  b.insert(b.end(), s.begin(), s.end());
}
void putRecord(Bytes& f, std::uint8_t op, const Bytes& content) {
  f.push_back(op);
  putLe(f, content.size(), 8);
  f.insert(f.end(), content.begin(), content.end());
}
Bytes messageRecord(std::uint16_t channel, std::uint32_t sequence, std::uint64_t log_time,
                    const std::string& data) {
  Bytes b;
  putLe(b, channel, 2);
  putLe(b, sequence, 4);
  putLe(b, log_time, 8);
  putLe(b, log_time + 1, 8);
  b.insert(b.end(), data.begin(), data.end());
  return b;
}

// Magic, Header, Schema 1, Channel 1 (/chatter), three Message records outside any chunk (log
// times 30, 10, 20), DataEnd; closed: Footer(0, 0, 0) and magic.
Bytes unchunkedFile(bool closed, std::uint16_t message_channel = 1) {
  Bytes f = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  Bytes header;
  putString(header, "ros2");
  putString(header, "hand");
  putRecord(f, 0x01, header);
  Bytes schema;
  putLe(schema, 1, 2);
  putString(schema, "std_msgs/msg/String");
  putString(schema, "ros2msg");
  putString(schema, "string data\n");
  putRecord(f, 0x03, schema);
  Bytes channel;
  putLe(channel, 1, 2);
  putLe(channel, 1, 2);
  putString(channel, "/chatter");
  putString(channel, "cdr");
  putLe(channel, 0, 4);  // empty metadata map
  putRecord(f, 0x04, channel);
  putRecord(f, 0x05, messageRecord(message_channel, 1, 30, "c"));
  putRecord(f, 0x05, messageRecord(1, 2, 10, "a"));
  putRecord(f, 0x05, messageRecord(1, 3, 20, "b"));
  Bytes data_end;
  putLe(data_end, 0, 4);
  putRecord(f, 0x0F, data_end);
  if (closed) {
    Bytes footer;
    putLe(footer, 0, 8);
    putLe(footer, 0, 8);
    putLe(footer, 0, 4);
    putRecord(f, 0x02, footer);
    f.insert(f.end(), {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'});
  }
  return f;
}

TEST(McapReader, MessagesOutsideChunksAreReadInLogTimeOrder) {
  for (const bool closed : {true, false}) {
    // GIVEN a hand-built file without chunks or summary, closed or not
    const std::string path = testPath("unchunked.mcap");
    const Bytes f = unchunkedFile(closed);
    writeBytes(path, f, f.size());
    Reader r;
    ASSERT_EQ(r.open(path), std::nullopt);
    EXPECT_FALSE(r.summaryRead());
    EXPECT_EQ(r.truncated(), !closed);
    EXPECT_EQ(r.library(), "hand");
    EXPECT_EQ(r.messageCount(), 3u);
    // THEN its messages come sorted by log time, with topic and schema name
    const Read all = readAll(r);
    EXPECT_EQ(all.error, "");
    ASSERT_EQ(all.messages.size(), 3u);
    std::string text;
    for (const MessageRecord& m : all.messages) {
      text += std::string(m.data.begin(), m.data.end());
      EXPECT_EQ(m.topic, "/chatter");
      EXPECT_EQ(m.schema_name, "std_msgs/msg/String");
      EXPECT_EQ(m.publish_time_ns, m.log_time_ns + 1);
    }
    EXPECT_EQ(text, "abc");
    EXPECT_EQ(all.messages[0].sequence, 2u);
  }
}

TEST(McapReader, MessageOnAnUndefinedChannelIsAnError) {
  // GIVEN a message naming channel 7, which no Channel record defines
  const std::string path = testPath("unknown_channel.mcap");
  const Bytes f = unchunkedFile(true, 7);
  writeBytes(path, f, f.size());
  Reader r;
  ASSERT_EQ(r.open(path), std::nullopt);
  const Read all = readAll(r);
  // THEN the two valid earlier messages come, then the error naming it
  EXPECT_EQ(all.messages.size(), 2u);
  EXPECT_NE(all.error.find("channel 7 has no Channel record"), std::string::npos) << all.error;
}

TEST(McapReader, EmptyMissingAndForeignFiles) {
  // GIVEN a recording with nothing written: it opens and has no message
  const std::string empty = testPath("empty.mcap");
  {
    Writer w;
    ASSERT_EQ(w.open(empty), std::nullopt);
    ASSERT_EQ(w.close(), std::nullopt);
  }
  Reader r;
  ASSERT_EQ(r.open(empty), std::nullopt);
  EXPECT_TRUE(r.summaryRead());
  EXPECT_EQ(r.messageCount(), 0u);
  MessageRecord m;
  EXPECT_FALSE(r.next(m));
  EXPECT_EQ(r.error(), "");
  // AND a missing file, a text file and a bare magic are refused with their reason
  const auto missing = r.open(testPath("nope/none.mcap"));
  ASSERT_TRUE(missing.has_value());
  EXPECT_NE(missing->find("cannot open"), std::string::npos) << *missing;
  EXPECT_FALSE(r.isOpen());
  const std::string text = testPath("text.mcap");
  const Bytes hello = {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd', '\n'};
  writeBytes(text, hello, hello.size());
  const auto foreign = r.open(text);
  ASSERT_TRUE(foreign.has_value());
  EXPECT_NE(foreign->find("not an MCAP file (bad magic at offset 0)"), std::string::npos)
      << *foreign;
  const Bytes magic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  writeBytes(text, magic, magic.size());
  const auto bare = r.open(text);
  ASSERT_TRUE(bare.has_value());
  EXPECT_NE(bare->find("no Header record"), std::string::npos) << *bare;
}

}  // namespace
}  // namespace trustfly::mcap
