// The lock-free planar SPSC ring, under two threads.
#include <gtest/gtest.h>
#include <argonaut/audio/ring.hpp>

#include <thread>

using namespace argonaut::audio;

TEST(PlanarRing, TwoThreadsPassEveryFrameInOrder) {
  PlanarRing ring(2, 1000);
  EXPECT_EQ(ring.capacity(), 1024u);
  constexpr std::size_t kTotal = 200000;
  std::thread producer([&] {
    std::vector<float> inter(2 * 37);
    std::size_t sent = 0;
    while (sent < kTotal) {
      const std::size_t n = std::min<std::size_t>(37, kTotal - sent);
      for (std::size_t i = 0; i < n; ++i) {
        inter[2 * i] = static_cast<float>(sent + i);
        inter[2 * i + 1] = -static_cast<float>(sent + i);
      }
      std::size_t done = 0;
      while (done < n) {
        done += ring.write_interleaved(inter.data() + 2 * done, 2, n - done);
        if (done < n) std::this_thread::yield();
      }
      sent += n;
    }
  });
  std::vector<float> a(64), b(64);
  float* dst[2] = {a.data(), b.data()};
  std::size_t got = 0;
  bool ok = true;
  while (got < kTotal) {
    const std::size_t n = ring.read_planar(dst, 64);
    for (std::size_t i = 0; i < n; ++i)
      ok = ok && a[i] == static_cast<float>(got + i) && b[i] == -static_cast<float>(got + i);
    got += n;
    if (n == 0) std::this_thread::yield();
  }
  producer.join();
  EXPECT_TRUE(ok);
  EXPECT_EQ(ring.consumed(), kTotal);
  EXPECT_EQ(ring.readable(), 0u);
}

TEST(PlanarRing, FullRingRefusesAndReportsSpace) {
  PlanarRing ring(1, 8);
  const float x[10] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  EXPECT_EQ(ring.write_interleaved(x, 1, 10), 8u);
  EXPECT_EQ(ring.writable(), 0u);
  EXPECT_EQ(ring.write_interleaved(x, 1, 1), 0u);
  float out[3];
  float* d[1] = {out};
  EXPECT_EQ(ring.read_planar(d, 3), 3u);
  EXPECT_EQ(out[2], 3.0f);
  EXPECT_EQ(ring.writable(), 3u);
  EXPECT_THROW(PlanarRing(0, 8), std::invalid_argument);
}
