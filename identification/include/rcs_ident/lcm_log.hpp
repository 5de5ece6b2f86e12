// Reader and writer of the LCM event-log format that lcm-logger writes
// (the same format as host/tools/lcmlog.py reads). Each event, big-endian:
//   uint32 sync word 0xEDA1DA01, int64 event number, int64 timestamp (us),
//   int32 channel length, int32 data length, channel bytes, data bytes.
// parse_lcm_log works on a byte buffer only (no I/O), so a fuzz target can
// drive it directly; every problem is a LogError naming the byte offset, never
// a crash or an unbounded allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace rcs_ident {

constexpr uint32_t kLcmSyncWord = 0xEDA1DA01u;
constexpr int kLcmHeaderBytes = 28;          // 4 + 8 + 8 + 4 + 4
constexpr int32_t kLcmMaxChannelLen = 1024;  // liblcm allows 63; slack before calling it absurd
constexpr int32_t kLcmMaxDataLen = 256 << 20;
extern const char kLcmSelfTestChannel[];     // "LCM_SELF_TEST", liblcm's start-up check: skipped

struct LogError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct LogEvent {
  int64_t event_number = 0;
  int64_t timestamp_us = 0;
  std::string channel;
  std::size_t data_offset = 0;  // into the parsed buffer
  std::size_t data_size = 0;
};

struct LogContents {
  std::vector<LogEvent> events;  // file order, self-test events excluded
  int self_test_skipped = 0;
  std::vector<std::pair<int64_t, int64_t>> event_number_gaps;  // (previous, next), next != previous + 1
};

// Parses a whole log held in memory. `name` prefixes messages (the path).
// Errors: empty buffer, bad sync word, absurd lengths, truncated last event.
LogContents parse_lcm_log(const uint8_t* data, std::size_t size, const std::string& name = "log");

// Reads a file into memory (errors: cannot open, read error).
std::vector<uint8_t> read_file_bytes(const std::string& path);

// Appends events in the log format (for the synthetic logs of rcs-ident synth and the tests).
class LcmLogWriter {
 public:
  void add(const std::string& channel, int64_t timestamp_us, const void* data, std::size_t size);
  template <class Msg>
  void add_message(const std::string& channel, int64_t timestamp_us, const Msg& m) {
    std::vector<uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
    m.encode(buf.data(), 0, static_cast<int>(buf.size()));
    add(channel, timestamp_us, buf.data(), buf.size());
  }
  const std::vector<uint8_t>& bytes() const { return bytes_; }
  void write(const std::string& path) const;  // throws std::runtime_error

 private:
  std::vector<uint8_t> bytes_;
  int64_t next_event_ = 0;
};

}  // namespace rcs_ident
