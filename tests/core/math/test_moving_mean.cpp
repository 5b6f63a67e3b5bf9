#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "core/math/moving_mean.hpp"

using namespace gimballab::core::math;

TEST(MovingMean, CentredWindowClippedAtTheEnds) {
  const std::vector<double> x{1, 2, 3, 4, 10};
  const std::vector<double> m = movingMean(x, 1, 1);
  ASSERT_EQ(m.size(), 5u);
  EXPECT_DOUBLE_EQ(m[0], 1.5);  // (1 + 2) / 2: clipped
  EXPECT_DOUBLE_EQ(m[1], 2.0);
  EXPECT_DOUBLE_EQ(m[2], 3.0);
  EXPECT_DOUBLE_EQ(m[3], 17.0 / 3.0);
  EXPECT_DOUBLE_EQ(m[4], 7.0);  // (4 + 10) / 2: clipped
}

TEST(MovingMean, EvenLengthAndTrailingWindows) {
  const std::vector<double> x{0, 1, 2, 3, 4, 5};
  // Length 4 centred: two samples before, one after.
  const std::vector<double> even = movingMean(x, 2, 1);
  EXPECT_DOUBLE_EQ(even[3], (1.0 + 2 + 3 + 4) / 4);
  EXPECT_DOUBLE_EQ(even[0], 0.5);
  EXPECT_DOUBLE_EQ(even[5], 4.0);  // 3, 4, 5
  // Trailing window of three samples.
  const std::vector<double> trailing = movingMean(x, 2, 0);
  EXPECT_DOUBLE_EQ(trailing[5], 4.0);
  EXPECT_DOUBLE_EQ(trailing[1], 0.5);
}

TEST(MovingMean, OneSampleWindowEmptyInputAndHugeWindow) {
  const std::vector<double> x{0.1, 0.7, -3.3};
  EXPECT_EQ(movingMean(x, 0, 0), x);  // unchanged, bit for bit
  EXPECT_TRUE(movingMean(std::vector<double>{}, 2, 2).empty());
  // A window longer than the series is the mean of the whole series everywhere.
  for (double v : movingMean(x, 1000, 1000)) EXPECT_NEAR(v, (0.1 + 0.7 - 3.3) / 3, 1e-15);
  const std::size_t huge = static_cast<std::size_t>(-1);
  for (double v : movingMean(x, huge, huge)) EXPECT_NEAR(v, (0.1 + 0.7 - 3.3) / 3, 1e-15);
}

TEST(MovingMean, MatchesDirectMeansOnRandomData) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(3.0, 2.0);
  std::vector<double> x(500);
  for (double& v : x) v = noise(rng);
  const std::vector<double> m = movingMean(x, 7, 3);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::size_t b = i >= 7 ? i - 7 : 0, e = std::min(x.size(), i + 4);
    double s = 0.0;
    for (std::size_t k = b; k < e; ++k) s += x[k];
    EXPECT_NEAR(m[i], s / static_cast<double>(e - b), 1e-12) << "sample " << i;
  }
}
