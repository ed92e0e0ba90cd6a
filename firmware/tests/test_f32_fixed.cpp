// Floats to fixed point from their bits (core/f32_fixed.h) against exact arithmetic: the
// PID gains arrive as binary32 and the firmware converts them without a float library.
#include <gtest/gtest.h>
#include <math.h>

#include <random>

#include "core/f32_fixed.h"
#include "core/pid.h"

using namespace mitotiani;

namespace {
// round(x * k), half up, in double: x has 24 significant bits and k's mantissa 24, so the
// product (48 bits) is exact, and so is every power-of-two scaling.
double exact_scaled(float x, Factor k) {
  return ldexp(static_cast<double>(x) * static_cast<double>(k.mantissa), -k.shift);
}

void expect_scaled(float x, Factor k, uint32_t max) {
  const double exact = exact_scaled(x, k);
  const uint32_t got = f32_scale(f32_bits(x), k, max);
  if (exact >= static_cast<double>(max)) {
    EXPECT_EQ(got, max) << x;
    return;
  }
  const double want = floor(exact + 0.5);
  // The fractions dropped inside the product are below 2^-29 of the value (f32_fixed.h):
  // only a value that close to a tie may round the other way.
  const double to_tie = fabs(exact - floor(exact) - 0.5);
  if (to_tie > ldexp(exact, -28) + 1e-9) {
    EXPECT_EQ(static_cast<double>(got), want) << "x=" << x << " exact=" << exact;
  } else {
    EXPECT_LE(fabs(static_cast<double>(got) - want), 1.0) << x;
  }
}
}  // namespace

TEST(F32Fixed, FactorsHoldTheirConstantExactly) {
  for (float f : {2560.0f, 655360.0f / 100.0f, 256000.0f, 10000.0f, 1.0f, 3.0e-3f, 1.0e9f}) {
    const Factor k = make_factor(f);
    EXPECT_GE(k.mantissa, 1u << 23);
    EXPECT_LT(k.mantissa, 1u << 24);
    EXPECT_EQ(ldexp(static_cast<double>(k.mantissa), -k.shift), static_cast<double>(f));
  }
}

TEST(F32Fixed, RandomGainsScaleAsExactArithmeticRounds) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> gain(0.0f, 120.0f);
  std::uniform_int_distribution<int> decade(-8, 2);
  const Factor factors[] = {kPFactor, kIFactor, kDFactor, kLimitFactor, make_factor(1.0f)};
  for (int i = 0; i < 100000; ++i) {
    const float x = gain(rng) * powf(10.0f, static_cast<float>(decade(rng)));
    for (const Factor& k : factors) expect_scaled(x, k, 2147483520UL);
  }
}

TEST(F32Fixed, SaturatesAtTheGivenMaximum) {
  expect_scaled(10.0f, kPFactor, 32767);    // 25600: fits
  expect_scaled(100.0f, kPFactor, 32767);   // 256000: saturates
  EXPECT_EQ(f32_scale(f32_bits(3.0e38f), kDFactor, 1000), 1000u);
  EXPECT_EQ(f32_scale(f32_bits(INFINITY), kPFactor, 32767), 32767u);
}

TEST(F32Fixed, NegativeNanZeroAndDenormalsGiveZero) {
  for (float x : {0.0f, -0.0f, -1.0f, -INFINITY, NAN, -NAN, 1.0e-40f, 1.0e-30f}) {
    EXPECT_EQ(f32_scale(f32_bits(x), kPFactor, 32767), 0u) << x;
  }
}

TEST(F32Fixed, RoundsHalfUp) {
  const Factor one = make_factor(1.0f);
  EXPECT_EQ(f32_scale(f32_bits(2.5f), one, 100), 3u);
  EXPECT_EQ(f32_scale(f32_bits(2.49f), one, 100), 2u);
  EXPECT_EQ(f32_scale(f32_bits(0.5f), one, 100), 1u);
  EXPECT_EQ(f32_scale(f32_bits(0.49f), one, 100), 0u);
}

TEST(F32Fixed, FiniteMeansNotNanAndNotInfinite) {
  EXPECT_TRUE(f32_is_finite(f32_bits(3.0e38f)));
  EXPECT_TRUE(f32_is_finite(f32_bits(-0.0f)));
  EXPECT_FALSE(f32_is_finite(f32_bits(INFINITY)));
  EXPECT_FALSE(f32_is_finite(f32_bits(-INFINITY)));
  EXPECT_FALSE(f32_is_finite(f32_bits(NAN)));
}
