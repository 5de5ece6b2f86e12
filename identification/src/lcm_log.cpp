#include "rcs_ident/lcm_log.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace rcs_ident {

const char kLcmSelfTestChannel[] = "LCM_SELF_TEST";

namespace {

uint64_t be(const uint8_t* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

void put_be(std::vector<uint8_t>& out, uint64_t v, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

}  // namespace

LogContents parse_lcm_log(const uint8_t* data, std::size_t size, const std::string& name) {
  if (size == 0) throw LogError(name + ": empty log file");
  LogContents out;
  std::size_t off = 0;
  bool have_last = false;
  int64_t last = 0;
  auto fail = [&](std::size_t at, const std::string& why) {
    throw LogError(name + ": byte " + std::to_string(at) + ": " + why + ", " + std::to_string(out.events.size()) +
                   " events read before it");
  };
  while (off < size) {
    if (size - off < static_cast<std::size_t>(kLcmHeaderBytes))
      fail(off, "truncated last event (event header cut after " + std::to_string(size - off) + " of 28 bytes)");
    const uint8_t* h = data + off;
    const uint32_t sync = static_cast<uint32_t>(be(h, 4));
    if (sync != kLcmSyncWord) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "bad sync word 0x%08X (expected 0x%08X): corrupt log", sync, kLcmSyncWord);
      fail(off, buf);
    }
    const int64_t number = static_cast<int64_t>(be(h + 4, 8));
    const int64_t stamp = static_cast<int64_t>(be(h + 12, 8));
    const int32_t chan_len = static_cast<int32_t>(be(h + 20, 4));
    const int32_t data_len = static_cast<int32_t>(be(h + 24, 4));
    if (chan_len <= 0 || chan_len > kLcmMaxChannelLen || data_len < 0 || data_len > kLcmMaxDataLen)
      fail(off, "absurd lengths (channel " + std::to_string(chan_len) + ", data " + std::to_string(data_len) +
                    " bytes): corrupt log");
    const std::size_t body = static_cast<std::size_t>(chan_len) + static_cast<std::size_t>(data_len);
    if (size - off - kLcmHeaderBytes < body)
      fail(off, "truncated last event (event " + std::to_string(number) + " cut after " +
                    std::to_string(size - off - kLcmHeaderBytes) + " of " + std::to_string(body) +
                    " channel+data bytes; file ends at byte " + std::to_string(size) + ")");
    LogEvent ev;
    ev.event_number = number;
    ev.timestamp_us = stamp;
    ev.channel.assign(reinterpret_cast<const char*>(h + kLcmHeaderBytes), static_cast<std::size_t>(chan_len));
    for (unsigned char c : ev.channel)
      if (c < 0x20 || c == 0x7f) fail(off, "channel name has control characters: corrupt log");
    ev.data_offset = off + kLcmHeaderBytes + static_cast<std::size_t>(chan_len);
    ev.data_size = static_cast<std::size_t>(data_len);
    // Gaps are judged on every event, the self-test included (it took a number too).
    // Unsigned: last + 1 overflows for last = INT64_MAX (found by tests/fuzz/fuzz_lcm_log).
    if (have_last && static_cast<uint64_t>(number) != static_cast<uint64_t>(last) + 1u)
      out.event_number_gaps.emplace_back(last, number);
    have_last = true;
    last = number;
    off += kLcmHeaderBytes + body;
    if (ev.channel == kLcmSelfTestChannel) {
      ++out.self_test_skipped;
      continue;
    }
    out.events.push_back(std::move(ev));
  }
  return out;
}

std::vector<uint8_t> read_file_bytes(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw LogError(path + ": cannot open log: " + std::strerror(errno));
  std::vector<uint8_t> out;
  uint8_t buf[1 << 16];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.insert(out.end(), buf, buf + n);
  const bool err = std::ferror(f);
  std::fclose(f);
  if (err) throw LogError(path + ": read error");
  return out;
}

void LcmLogWriter::add(const std::string& channel, int64_t timestamp_us, const void* data, std::size_t size) {
  put_be(bytes_, kLcmSyncWord, 4);
  put_be(bytes_, static_cast<uint64_t>(next_event_++), 8);
  put_be(bytes_, static_cast<uint64_t>(timestamp_us), 8);
  put_be(bytes_, channel.size(), 4);
  put_be(bytes_, size, 4);
  bytes_.insert(bytes_.end(), channel.begin(), channel.end());
  const uint8_t* p = static_cast<const uint8_t*>(data);
  bytes_.insert(bytes_.end(), p, p + size);
}

void LcmLogWriter::write(const std::string& path) const {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error(path + ": cannot write: " + std::strerror(errno));
  const bool ok = std::fwrite(bytes_.data(), 1, bytes_.size(), f) == bytes_.size();
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(path + ": write failed");
}

}  // namespace rcs_ident
