#pragma once
/// \file moving_mean.hpp
/// Moving mean of a sample series over a window around each sample, by prefix sums (O(n) for
/// any window length). Used for the smoothing of the thesis section detector
/// (core/evaluation/static_sections.hpp) and, through core/math/stillness.hpp, for the windowed
/// measures of the stillness detectors.
#include <cstddef>
#include <span>
#include <vector>

namespace gimballab::core::math {

/// Mean of x over the window [i - before, i + after] of every sample i, clipped at the ends of
/// the series (the first and last windows hold fewer samples). before = after = h is the
/// centred mean of 2h + 1 samples; a centred window of an even length L is before = L / 2,
/// after = L / 2 - 1. A window of one sample (0, 0) returns x unchanged.
std::vector<double> movingMean(std::span<const double> x, std::size_t before, std::size_t after);

}  // namespace gimballab::core::math
