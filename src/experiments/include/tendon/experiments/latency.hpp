#pragma once
// Wake-up latency of a 1 kHz loop, for the late-tick scenarios (host only):
// a histogram as cyclictest writes it (--histfile: "latency_us count" per
// line, '#' comments), the built-in one measured on the development machine
// (data/latency/cyclictest-1khz.hist), and draws from it that are a pure
// function of (seed, deadline), so that a run repeats bit for bit and its
// slices can run anywhere.

#include <cstdint>
#include <string>
#include <vector>

namespace tendon::experiments {

struct LatencyHistogram {
  std::string source;                     // where it came from (a file name, or "built-in")
  std::vector<std::int64_t> latency_ns;   // the bins' latencies, increasing [ns]
  std::vector<std::uint64_t> cumulative;  // samples at or below each bin
  std::uint64_t total() const { return cumulative.empty() ? 0 : cumulative.back(); }
  /// The latency at quantile p in [0, 1] [ns].
  std::int64_t quantile(double p) const;
  /// The latency of draw u in [0, 1): the inverse of the distribution [ns].
  std::int64_t draw(double u) const;
};

/// Parses cyclictest's histogram; Error naming `source` and the line
/// for anything else (a line that is not two non-negative integers, bins
/// out of order, no sample at all).
LatencyHistogram parse_latency_histogram(const std::string& text, const std::string& source);
/// Reads and parses a histogram file (Error if it cannot be read).
LatencyHistogram load_latency_histogram(const std::string& path);
/// The built-in histogram (cyclictest on the development machine).
const LatencyHistogram& builtin_latency();

/// A uniform draw in [0, 1) that depends on (seed, index) alone
/// (SplitMix64 of both).
double uniform_of(std::uint64_t seed, std::uint64_t index);

}  // namespace tendon::experiments
