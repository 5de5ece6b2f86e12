#include "log_writer.hpp"

#include <sys/time.h>
#include <time.h>

#include <cstring>

namespace rcs_batch {

namespace {

constexpr uint32_t kSync = 0xEDA1DA01u;
constexpr std::size_t kBufferBytes = 1 << 20;

// Big-endian bytes of v at p.
void put_be(uint8_t* p, uint64_t v, int bytes) {
  for (int i = bytes - 1; i >= 0; --i, v >>= 8) p[i] = static_cast<uint8_t>(v);
}

int64_t mono_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

int64_t now_us() {  // the receive time a logger stamps (LCM: gettimeofday)
  timeval tv;
  gettimeofday(&tv, nullptr);
  return static_cast<int64_t>(tv.tv_sec) * 1000000 + tv.tv_usec;
}

}  // namespace

LogWriter::LogWriter(const std::string& path) : path_(path) {
  if (!path_.empty()) f_ = std::fopen(path_.c_str(), "wb");
  buf_.resize(kBufferBytes);
}

LogWriter::~LogWriter() { close(); }

void LogWriter::write(const char* channel, const uint8_t* data, uint32_t size) {
  if (!f_) return;
  const int64_t t0 = time_ns_ ? mono_ns() : 0;
  const uint32_t clen = static_cast<uint32_t>(std::strlen(channel));
  const std::size_t need = 28 + clen + size;
  if (len_ + need > buf_.size()) flush();
  if (need > buf_.size()) buf_.resize(need);
  uint8_t* p = buf_.data() + len_;
  put_be(p, kSync, 4);
  put_be(p + 4, static_cast<uint64_t>(events_++), 8);
  put_be(p + 12, static_cast<uint64_t>(now_us()), 8);
  put_be(p + 20, clen, 4);
  put_be(p + 24, size, 4);
  std::memcpy(p + 28, channel, clen);
  std::memcpy(p + 28 + clen, data, size);
  len_ += need;
  if (time_ns_) *time_ns_ += mono_ns() - t0;
}

void LogWriter::flush() {
  if (f_ && len_ && std::fwrite(buf_.data(), 1, len_, f_) != len_) failed_ = true;
  len_ = 0;
}

bool LogWriter::close() {
  if (!f_) return !failed_;
  flush();
  if (std::fclose(f_) != 0) failed_ = true;
  f_ = nullptr;
  return !failed_;
}

}  // namespace rcs_batch
