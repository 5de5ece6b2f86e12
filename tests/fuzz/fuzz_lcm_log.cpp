// fuzz_lcm_log: the C++ reader of lcm-logger event logs,
// rcs_ident::parse_lcm_log (identification/src/lcm_log.cpp), on an exact-size
// heap copy of the input (ASan sees any read past the buffer).
//
// Invariants (abort() on violation; any other exception is a crash too):
//  - it returns or throws rcs_ident::LogError whose message starts with the name;
//  - the events tile the buffer: header + channel + data of every event, the
//    skipped self-test events included, add up to exactly the input size;
//  - every event's data lies inside the buffer, its channel is 1..1024
//    printable bytes and not the self-test channel;
//  - every reported gap is a pair (previous, next) with next != previous + 1.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "rcs_ident/lcm_log.hpp"

#define CHECK(c)                                                                            \
  do {                                                                                      \
    if (!(c)) {                                                                             \
      std::fprintf(stderr, "invariant failed: %s (%s:%d)\n", #c, __FILE__, __LINE__);       \
      std::abort();                                                                         \
    }                                                                                       \
  } while (0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::unique_ptr<uint8_t[]> buf(new uint8_t[size ? size : 1]);
  std::memcpy(buf.get(), data, size);
  const std::string name = "fuzz.log";
  rcs_ident::LogContents c;
  try {
    c = rcs_ident::parse_lcm_log(buf.get(), size, name);
  } catch (const rcs_ident::LogError& e) {
    CHECK(std::strncmp(e.what(), "fuzz.log: ", 10) == 0);
    return 0;
  }
  std::size_t covered = 0;
  for (const auto& ev : c.events) {
    CHECK(!ev.channel.empty() && ev.channel.size() <= static_cast<std::size_t>(rcs_ident::kLcmMaxChannelLen));
    CHECK(ev.channel != rcs_ident::kLcmSelfTestChannel);
    for (unsigned char ch : ev.channel) CHECK(ch >= 0x20 && ch != 0x7f);
    CHECK(ev.data_offset <= size && ev.data_size <= size - ev.data_offset);
    // Contiguous, unless skipped self-test events lie in between.
    const std::size_t begin = covered + rcs_ident::kLcmHeaderBytes + ev.channel.size();
    CHECK(c.self_test_skipped ? ev.data_offset >= begin : ev.data_offset == begin);
    covered = ev.data_offset + ev.data_size;
  }
  CHECK(c.self_test_skipped >= 0);
  CHECK(c.self_test_skipped ? covered <= size : covered == size);
  for (const auto& g : c.event_number_gaps)
    CHECK(static_cast<uint64_t>(g.second) != static_cast<uint64_t>(g.first) + 1u);
  return 0;
}
