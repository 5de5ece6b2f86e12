#include "log_writer.hpp"

#include <sys/time.h>

#include <cstring>

namespace rcs_batch {

namespace {

constexpr uint32_t kSync = 0xEDA1DA01u;
constexpr std::size_t kFlushBytes = 1 << 20;

void put_be(std::vector<uint8_t>* b, uint64_t v, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) b->push_back(static_cast<uint8_t>(v >> (8 * i)));
}

int64_t now_us() {  // the receive time a logger stamps (LCM: gettimeofday)
  timeval tv;
  gettimeofday(&tv, nullptr);
  return static_cast<int64_t>(tv.tv_sec) * 1000000 + tv.tv_usec;
}

}  // namespace

LogWriter::LogWriter(const std::string& path) : path_(path) {
  if (!path_.empty()) f_ = std::fopen(path_.c_str(), "wb");
  buf_.reserve(kFlushBytes + 65536);
}

LogWriter::~LogWriter() { close(); }

void LogWriter::write(const char* channel, const uint8_t* data, uint32_t size) {
  if (!f_) return;
  const uint32_t clen = static_cast<uint32_t>(std::strlen(channel));
  put_be(&buf_, kSync, 4);
  put_be(&buf_, static_cast<uint64_t>(events_++), 8);
  put_be(&buf_, static_cast<uint64_t>(now_us()), 8);
  put_be(&buf_, clen, 4);
  put_be(&buf_, size, 4);
  buf_.insert(buf_.end(), channel, channel + clen);
  buf_.insert(buf_.end(), data, data + size);
  if (buf_.size() >= kFlushBytes) flush();
}

void LogWriter::flush() {
  if (f_ && !buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size()) failed_ = true;
  buf_.clear();
}

bool LogWriter::close() {
  if (!f_) return !failed_;
  flush();
  if (std::fclose(f_) != 0) failed_ = true;
  f_ = nullptr;
  return !failed_;
}

}  // namespace rcs_batch
