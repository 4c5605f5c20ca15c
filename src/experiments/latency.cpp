#include "tendon/experiments/latency.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "tendon/experiments/common.hpp"
#include "latency_cyclictest.hpp"

namespace tendon::experiments {

std::int64_t LatencyHistogram::quantile(double p) const {
  if (cumulative.empty()) return 0;
  const double want = std::clamp(p, 0.0, 1.0) * static_cast<double>(total());
  for (std::size_t i = 0; i < cumulative.size(); ++i)
    if (static_cast<double>(cumulative[i]) >= want) return latency_ns[i];
  return latency_ns.back();
}

std::int64_t LatencyHistogram::draw(double u) const {
  if (cumulative.empty()) return 0;
  // The first bin whose cumulative count exceeds u * total.
  const auto want = static_cast<std::uint64_t>(std::clamp(u, 0.0, 1.0) * static_cast<double>(total()));
  const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), want);
  const auto i = it == cumulative.end() ? cumulative.size() - 1 : static_cast<std::size_t>(it - cumulative.begin());
  return latency_ns[i];
}

LatencyHistogram parse_latency_histogram(const std::string& text, const std::string& source) {
  LatencyHistogram h;
  h.source = source;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  std::uint64_t sum = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    std::istringstream fields(line);
    long long us = -1, count = -1;
    std::string rest;
    if (!(fields >> us >> count) || (fields >> rest) || us < 0 || count < 0)
      throw Error(source + ":" + std::to_string(number) +
                  ": expected two non-negative integers, 'latency_us count' (cyclictest --histfile)");
    if (!h.latency_ns.empty() && us * 1000 <= h.latency_ns.back())
      throw Error(source + ":" + std::to_string(number) + ": latencies must increase from line to line");
    if (count == 0) continue;
    sum += static_cast<std::uint64_t>(count);
    h.latency_ns.push_back(static_cast<std::int64_t>(us) * 1000);
    h.cumulative.push_back(sum);
  }
  if (sum == 0) throw Error(source + ": no sample in the histogram");
  return h;
}

LatencyHistogram load_latency_histogram(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw Error(path + ": cannot open the latency histogram");
  std::ostringstream text;
  text << f.rdbuf();
  return parse_latency_histogram(text.str(), path);
}

const LatencyHistogram& builtin_latency() {
  static const LatencyHistogram h =
      parse_latency_histogram(kBuiltinLatencyHistogram, "built-in (data/latency/cyclictest-1khz.hist)");
  return h;
}

double uniform_of(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (index + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace tendon::experiments
