// Quadrature decoding: x4 counting in both directions, illegal transitions flagged.
#include <gtest/gtest.h>

#include "core/quadrature.h"

using mitotiani::QuadratureDecoder;

namespace {
// Forward is A leading B: 00 -> 01 -> 11 -> 10 (ab = A | B << 1).
const uint8_t kForward[4] = {0b00, 0b01, 0b11, 0b10};
}  // namespace

TEST(Quadrature, CountsEveryEdgeOfBothChannelsForward) {
  QuadratureDecoder d;
  d.reset(0b00, 0);
  for (int i = 1; i <= 400; ++i) d.update(kForward[i % 4], static_cast<uint32_t>(i) * 10);
  EXPECT_EQ(d.count(), 400);
  EXPECT_EQ(d.last_edge_us(), 4000u);
  EXPECT_EQ(d.errors(), 0);
}

TEST(Quadrature, CountsDownInReverse) {
  QuadratureDecoder d;
  d.reset(0b00, 0);
  for (int i = 1; i <= 12; ++i) d.update(kForward[(4 - i % 4) % 4], static_cast<uint32_t>(i));
  EXPECT_EQ(d.count(), -12);
}

TEST(Quadrature, PowerUpLevelsAreNotMotion) {
  QuadratureDecoder d;
  d.reset(0b11, 5);  // starts mid-cycle
  d.update(0b11, 6);
  EXPECT_EQ(d.count(), 0);
  d.update(0b10, 7);  // 11 -> 10 is one step forward
  EXPECT_EQ(d.count(), 1);
}

TEST(Quadrature, UnchangedLevelsAreIgnored) {
  QuadratureDecoder d;
  d.reset(0b01, 0);
  d.update(0b01, 100);
  EXPECT_EQ(d.count(), 0);
  EXPECT_EQ(d.last_edge_us(), 0u);  // not an edge: the time is not taken
}

TEST(Quadrature, IllegalTransitionIsFlaggedAndNotCounted) {
  QuadratureDecoder d;
  d.reset(0b00, 0);
  d.update(0b01, 10);
  d.update(0b10, 20);  // 01 -> 10: both channels changed at once
  EXPECT_EQ(d.count(), 1);
  EXPECT_EQ(d.errors(), 1);
  EXPECT_EQ(d.last_edge_us(), 10u);
  d.update(0b00, 30);  // decoding continues from the new levels: 10 -> 00 is forward
  EXPECT_EQ(d.count(), 2);
}

TEST(Quadrature, ErrorCountSaturates) {
  QuadratureDecoder d;
  d.reset(0b00, 0);
  for (int i = 0; i < 600; ++i) d.update(i % 2 ? 0b00 : 0b11, static_cast<uint32_t>(i));
  EXPECT_EQ(d.errors(), 255);
  EXPECT_EQ(d.count(), 0);
}
