// The MCU's split decoder (16-bit edge fields folded every tick into 32-bit readings)
// against the full-width decoder the SIL uses, on the same edges.
#include <gtest/gtest.h>

#include <random>

#include "core/quadrature.h"

using mitotiani::QuadratureDecoder;
using mitotiani::QuadratureEdges;
using mitotiani::QuadratureWidener;

namespace {
const uint8_t kForward[4] = {0b00, 0b01, 0b11, 0b10};
const uint32_t kTickPeriod = 2500;  // control ticks every 10 ms, in 4 us clock units

struct Split {
  QuadratureEdges<int16_t, uint16_t> edges;
  QuadratureWidener widener;
  void reset(uint8_t ab, uint32_t t) {
    edges.reset(ab, static_cast<uint16_t>(t));
    widener.reset(static_cast<uint16_t>(t), t);
  }
  void update(uint8_t ab, uint32_t t) {
    edges.update(ab, [t] { return static_cast<uint16_t>(t); });
  }
};

// Edges of a wheel moving by `steps` (+-1 legal, 2 illegal) at random gaps; a fold at
// every tick boundary, compared with the full decoder. Starts at t0 so the clock wraps.
void run(uint32_t seed, uint32_t t0, int n_edges, uint32_t max_gap, int forward_bias_pct) {
  std::mt19937 rng(seed);
  QuadratureDecoder full;
  Split split;
  int pos = 0;
  full.reset(kForward[0], t0);
  split.reset(kForward[0], t0);
  uint32_t t = t0, next_tick = t0 + kTickPeriod;
  for (int i = 0; i < n_edges; ++i) {
    t += 1 + rng() % max_gap;
    while (static_cast<int32_t>(t - next_tick) >= 0) {  // ticks before this edge
      split.widener.fold(split.edges, next_tick);
      ASSERT_EQ(split.widener.count(), full.count()) << "edge " << i;
      ASSERT_EQ(split.widener.last_edge(), full.last_edge_us()) << "edge " << i;
      next_tick += kTickPeriod;
    }
    const uint32_t r = rng() % 100;
    pos += r < 2 ? 2 : (static_cast<int>(r) < forward_bias_pct ? 1 : -1);
    const uint8_t ab = kForward[((pos % 4) + 4) % 4];
    full.update(ab, t);
    split.update(ab, t);
  }
  split.widener.fold(split.edges, t);
  EXPECT_EQ(split.widener.count(), full.count());
  EXPECT_EQ(split.widener.last_edge(), full.last_edge_us());
  EXPECT_EQ(split.edges.errors, full.errors());
}
}  // namespace

TEST(QuadratureWidener, MatchesTheFullDecoderAtFullSpeedPastThe16BitCount) {
  // ~3,700 edges/s (25 rad/s): a gap of ~67 clock units; 100,000 net-forward edges
  // wrap the 16-bit count three times.
  for (uint32_t seed = 1; seed <= 3; ++seed) run(seed, 0xFFF00000u, 100000, 130, 95);
}

TEST(QuadratureWidener, MatchesTheFullDecoderWithLongPausesAndReversals) {
  // Gaps up to ~1 s: more than the 16-bit stamp's 262 ms between edges.
  for (uint32_t seed = 10; seed <= 13; ++seed) run(seed, 0xFFFFF000u, 3000, 250000, 50);
}

TEST(QuadratureWidener, NetZeroEdgesBetweenTicksStillMoveTheEdgeTime) {
  Split split;
  split.reset(0b00, 100);
  split.update(0b01, 200);
  split.update(0b00, 300);  // back again: the count is unchanged
  split.widener.fold(split.edges, 400);
  EXPECT_EQ(split.widener.count(), 0);
  EXPECT_EQ(split.widener.last_edge(), 300u);
}

TEST(QuadratureWidener, NoEdgeKeepsTheLastEdgeTimeAcrossTheStampWrap) {
  Split split;
  split.reset(0b00, 0);
  split.update(0b01, 1000);
  for (uint32_t t = kTickPeriod; t < 200000; t += kTickPeriod) split.widener.fold(split.edges, t);
  EXPECT_EQ(split.widener.count(), 1);
  EXPECT_EQ(split.widener.last_edge(), 1000u);  // 200,000 units later, past 65,536
}
