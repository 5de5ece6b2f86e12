// rcs-logger's udpm receiver against liblcm's publisher (the peer that defines
// the wire format): short messages, a message liblcm splits into fragments,
// fragments out of order, and datagrams that are not LCM, on a private port.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <lcm/lcm.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <iterator>
#include <string>
#include <vector>

extern "C" {
#include "udpm_rx.h"
}

namespace {

const char kUrl[] = "udpm://239.255.76.67:7811?ttl=0";

struct Got {
  std::vector<std::string> channels;
  std::vector<std::vector<uint8_t>> data;
};

void collect(const char* channel, const uint8_t* data, uint32_t size, int64_t recv_utime, void* user) {
  auto* g = static_cast<Got*>(user);
  EXPECT_GT(recv_utime, 1600000000LL * 1000000);  // a receive time since the epoch
  g->channels.push_back(channel);
  g->data.emplace_back(data, data + size);
}

// Drains until n messages came or a second passed.
Got receive(udpm_rx* rx, size_t n) {
  Got g;
  for (int i = 0; i < 100 && g.channels.size() < n; ++i) {
    pollfd p = {udpm_rx_fd(rx), POLLIN, 0};
    poll(&p, 1, 10);
    EXPECT_GE(udpm_rx_drain(rx, collect, &g), 0);
  }
  return g;
}

std::vector<uint8_t> pattern(size_t n) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(i * 7 + i / 251);
  return v;
}

// A datagram sent by hand to the group, from fd (one sender: fragments are
// put together per sender address and port).
void send_raw(int fd, const std::vector<uint8_t>& d) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(7811);
  inet_aton("239.255.76.67", &a.sin_addr);
  ASSERT_EQ(sendto(fd, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a),
            static_cast<ssize_t>(d.size()));
}

void put32(std::vector<uint8_t>* v, uint32_t x) {
  for (int s = 24; s >= 0; s -= 8) v->push_back(static_cast<uint8_t>(x >> s));
}

TEST(LoggerUdpm, TakesWhatLiblcmPublishesShortAndFragmented) {
  char why[256] = "";
  udpm_rx* rx = udpm_rx_open(kUrl, why, sizeof why);
  ASSERT_NE(rx, nullptr) << why;
  lcm_t* lcm = lcm_create(kUrl);
  ASSERT_NE(lcm, nullptr);
  const auto small = pattern(300), big = pattern(200000);  // liblcm splits > 65,499 bytes
  ASSERT_EQ(lcm_publish(lcm, "SMALL", small.data(), small.size()), 0);
  ASSERT_EQ(lcm_publish(lcm, "BIG_ONE", big.data(), big.size()), 0);
  ASSERT_EQ(lcm_publish(lcm, "EMPTY", "", 0), 0);
  const Got g = receive(rx, 3);
  ASSERT_EQ(g.channels.size(), 3u);
  EXPECT_EQ(g.channels[0], "SMALL");
  EXPECT_EQ(g.data[0], small);
  EXPECT_EQ(g.channels[1], "BIG_ONE");
  EXPECT_EQ(g.data[1], big);
  EXPECT_EQ(g.channels[2], "EMPTY");
  EXPECT_TRUE(g.data[2].empty());
  EXPECT_EQ(udpm_rx_bad(rx), 0);
  EXPECT_EQ(udpm_rx_dropped(rx), 0);
  lcm_destroy(lcm);
  udpm_rx_close(rx);
}

TEST(LoggerUdpm, SocketFilterKeepsTheNamedChannelsAndEveryFragment) {
  // The same datagrams to a plain receiver (the peer: it hears all) and to one
  // that keeps ARM_STATE and CTRL_RESET. The receiver itself does not look at
  // channel names: what it does not get, the kernel dropped.
  char why[256] = "";
  udpm_rx* all = udpm_rx_open(kUrl, why, sizeof why);
  ASSERT_NE(all, nullptr) << why;
  udpm_rx* some = udpm_rx_open(kUrl, why, sizeof why);
  ASSERT_NE(some, nullptr) << why;
  const char* const keep[] = {"ARM_STATE", "CTRL_RESET"};
  ASSERT_EQ(udpm_rx_keep(some, keep, 2, why, sizeof why), 0) << why;
  lcm_t* lcm = lcm_create(kUrl);
  ASSERT_NE(lcm, nullptr);
  const auto body = pattern(40), big = pattern(100000);
  const char* const sent[] = {"ARM_STATE_X", "ARM_STATE", "ARM_STAT", "E", "CTRL_RESET", "OTHER", "BIG_ONE"};
  for (const char* ch : sent) {
    const auto& d = std::string(ch) == "BIG_ONE" ? big : body;
    ASSERT_EQ(lcm_publish(lcm, ch, d.data(), d.size()), 0);
  }
  const Got g_all = receive(all, 7);
  ASSERT_EQ(g_all.channels, std::vector<std::string>(std::begin(sent), std::end(sent)));
  const Got g = receive(some, 3);
  EXPECT_EQ(g.channels, (std::vector<std::string>{"ARM_STATE", "CTRL_RESET", "BIG_ONE"}));
  ASSERT_EQ(g.data.size(), 3u);
  EXPECT_EQ(g.data[0], body);
  EXPECT_EQ(g.data[2], big);   // a long message's fragments all pass
  EXPECT_EQ(udpm_rx_bad(some), 0);
  // a spin ends as soon as the callback says it has what it waits for
  struct Flag {
    int done = 0;
  } f;
  ASSERT_EQ(lcm_publish(lcm, "CTRL_RESET", body.data(), body.size()), 0);
  auto set = [](const char*, const uint8_t*, uint32_t, int64_t, void* u) { static_cast<Flag*>(u)->done = 1; };
  EXPECT_EQ(udpm_rx_spin(some, 10000000, &f.done, set, &f), 1);
  EXPECT_EQ(f.done, 1);
  lcm_destroy(lcm);
  udpm_rx_close(some);
  udpm_rx_close(all);
}

TEST(LoggerUdpm, FragmentsInAnyOrderMakeOneMessageAndJunkIsCounted) {
  char why[256] = "";
  udpm_rx* rx = udpm_rx_open(kUrl, why, sizeof why);
  ASSERT_NE(rx, nullptr) << why;
  // "LC03" fragments of a 10-byte message on channel "X", by the protocol:
  // seqno, size, offset, fragment number, count; the channel opens fragment 0.
  auto frag = [](uint16_t no, uint32_t offset, const char* bytes, size_t n) {
    std::vector<uint8_t> d;
    put32(&d, 0x4c433033u);
    put32(&d, 42);
    put32(&d, 10);
    put32(&d, offset);
    d.push_back(0);
    d.push_back(static_cast<uint8_t>(no));
    d.push_back(0);
    d.push_back(2);
    if (no == 0) d.insert(d.end(), {'X', 0});
    d.insert(d.end(), bytes, bytes + n);
    return d;
  };
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  const unsigned char ttl = 0;
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
  send_raw(fd, frag(1, 4, "456789", 6));   // the second fragment first
  send_raw(fd, frag(0, 0, "0123", 4));
  send_raw(fd, {'n', 'o', 't', ' ', 'l', 'c', 'm', '!'});
  std::vector<uint8_t> no_nul;
  put32(&no_nul, 0x4c433032u);
  put32(&no_nul, 1);
  no_nul.insert(no_nul.end(), {'A', 'B'});  // a short message whose channel never ends
  send_raw(fd, no_nul);
  close(fd);
  const Got g = receive(rx, 1);
  usleep(20000);
  Got rest;
  udpm_rx_drain(rx, collect, &rest);
  ASSERT_EQ(g.channels.size(), 1u);
  EXPECT_EQ(g.channels[0], "X");
  EXPECT_EQ(std::string(g.data[0].begin(), g.data[0].end()), "0123456789");
  EXPECT_TRUE(rest.channels.empty());
  EXPECT_EQ(udpm_rx_bad(rx), 2);
  udpm_rx_close(rx);
}

TEST(LoggerUdpm, BadUrlsAreRefusedWithAReason) {
  char why[256] = "";
  EXPECT_EQ(udpm_rx_open("udpm://239.255.76.67:99999", why, sizeof why), nullptr);
  EXPECT_NE(std::string(why).find("port"), std::string::npos) << why;
  EXPECT_EQ(udpm_rx_open("udpm://not.an.address:7667", why, sizeof why), nullptr);
  EXPECT_NE(std::string(why).find("address"), std::string::npos) << why;
  EXPECT_TRUE(udpm_rx_handles("udpm://239.255.76.67:7667"));
  EXPECT_FALSE(udpm_rx_handles("file:///tmp/x.lcmlog?mode=w"));
}

}  // namespace
