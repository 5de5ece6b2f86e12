// lcm-logger's event-log file written directly (no UDP): per event the sync
// word 0xEDA1DA01, the event number, the timestamp in us, the channel's and
// the data's lengths (all big-endian), the channel, the data. lcm-logplayer,
// lcm-spy and host/tools read it as a logged run.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace rcs_batch {

class LogWriter {
 public:
  // path "": nothing is written (the messages are still encoded).
  explicit LogWriter(const std::string& path);
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;
  bool good() const { return path_.empty() || f_ != nullptr; }
  void write(const char* channel, const uint8_t* data, uint32_t size);
  // False if a write failed.
  bool close();
  int64_t events() const { return events_; }
  // Profiling: the wall time spent in write() is added to *ns (nullptr: not timed).
  void time_into(int64_t* ns) { time_ns_ = ns; }

 private:
  void flush();
  std::string path_;
  FILE* f_ = nullptr;
  std::vector<uint8_t> buf_;  // events not yet written: buf_[0, len_)
  std::size_t len_ = 0;
  int64_t events_ = 0;
  bool failed_ = false;
  int64_t* time_ns_ = nullptr;
};

}  // namespace rcs_batch
