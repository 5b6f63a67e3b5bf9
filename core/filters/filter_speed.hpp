#pragma once
/// \file filter_speed.hpp
/// In-process throughput measurement of the filters (for `gimballab-cli bench`; the Google
/// Benchmarks in tests/bench/bench_filters.cpp are the reference measurement).
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

namespace gimballab::core::filters {

/// Runs each streaming filter (or only `only_filter` when not empty) over `samples` synthetic
/// IMU samples (a smoothly rotating sensor at 200 Hz with gravity, noise and a gyro bias), best
/// of three runs, single thread. Returns {"madgwick": {"ns_per_update": 12.3,
/// "wall_ns_per_update": 12.5, "samples": N}, ...}: ns_per_update is thread CPU time (robust
/// when other processes share the cores), wall_ns_per_update the elapsed time;
/// an unknown or batch-only `only_filter` gives {"error": "..."}. samples is clamped to >= 1000.
nlohmann::json measureFilterSpeed(const std::string& only_filter, std::size_t samples);

}  // namespace gimballab::core::filters
