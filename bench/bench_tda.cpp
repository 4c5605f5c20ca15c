// Latency of the tension distribution solvers (Problem 1).
//
// Names: tda/SOLVER/INPUTS for the R2 index finger in double, SOLVER one of
//   floor    the bare v = R^+ tau* product, the part no solver can avoid
//   exact    the closed-form solver (the default)
//   paper    Algorithm 2, cap 3
//   simplex  the simplex method of Appendix B
//   glpk     the same two-stage LP through GLPK: one problem object, only
//            the torque column, the objective and alpha's bounds change,
//            glp_simplex with its default settings
//   glpk_dual  the same with the dual simplex and standard pricing, the
//            fastest GLPK setting found for this LP
// and INPUTS one of
//   feasible   R f for f uniform in [f_min, f_max]: alpha = 1
//   saturated  uniform over the section 5.2 range, [-50, 100] in-lb per joint
// Each benchmark cycles through a pool of 4096 precomputed inputs, so that
// the branch predictor cannot learn them. Further names:
//   tda/float/SOLVER/INPUTS       the same in float (the firmware shape)
//   tda/N<n>/{floor,exact}/random random maps with n joints, n = 1..6
//   tda/grid/{exact,paper}        the full 151^3 grid of section 5.2 per iteration
//   tda/exact/worst/<what>        the slowest single input a scan found
//                                 (the scan runs unless --benchmark_filter
//                                 is given without the word "worst")
//   tda/exact/subnormal           a pool of subnormal torques
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <tendon/tendon.hpp>

#include "bench_tda_pool.hpp"
#include "tda_reference.hpp"

namespace {

using tendon_bench::JointVectors;
using tendon_bench::kMask;
using tendon_bench::kPool;

constexpr double kInLb = 0.1129848;
constexpr double kFmin = 8.9;
constexpr double kFmax = 178.0;

template <class S>
JointVectors<3, S> r2_pool(bool feasible) {
  const auto map = *tendon::presets::r2_index<double>();
  std::mt19937_64 rng(feasible ? 11 : 12);
  std::uniform_real_distribution<double> uf(kFmin, kFmax);
  std::uniform_real_distribution<double> ut(-50.0 * kInLb, 100.0 * kInLb);
  JointVectors<3, S> pool;
  for (std::size_t i = 0; i < kPool; ++i) {
    Eigen::Vector3d tau;
    if (feasible) {
      Eigen::Vector4d f;
      for (int j = 0; j < 4; ++j) f(j) = uf(rng);
      tau = map.R() * f;
    } else {
      for (int j = 0; j < 3; ++j) tau(j) = ut(rng);
    }
    pool.push_back(tau.cast<S>());
  }
  return pool;
}

template <class S>
void floor_bench(benchmark::State& state, bool feasible) {
  const auto map = *tendon::presets::r2_index<S>();
  const auto pool = r2_pool<S>(feasible);
  const auto pinv = map.pseudo_inverse();
  std::size_t i = 0;
  Eigen::Matrix<S, 4, 1> v;
  for (auto _ : state) {
    v.noalias() = pinv * pool[i++ & kMask];
    benchmark::DoNotOptimize(v);
  }
}

template <class S>
void solver_bench(benchmark::State& state, tendon::Algorithm alg, bool feasible) {
  const auto map = *tendon::presets::r2_index<S>();
  const auto tda = *tendon::TensionDistribution<3, S>::create(map, {S(kFmin), S(kFmax)}, {alg, 3});
  const auto pool = r2_pool<S>(feasible);
  std::size_t i = 0;
  typename tendon::TensionDistribution<3, S>::Result r;
  long scaled = 0;
  for (auto _ : state) {
    const tendon::SolveStatus st = tda.solve(pool[i++ & kMask], r);
    benchmark::DoNotOptimize(r);
    scaled += st == tendon::SolveStatus::scaled ? 1 : 0;
  }
  state.counters["scaled_fraction"] = static_cast<double>(scaled) / static_cast<double>(state.iterations());
}

// dual = false: glp_simplex with its defaults (primal, projected steepest
// edge), the way most users call it. dual = true: the fastest setting found
// here for this LP, the dual simplex with standard pricing.
void glpk_bench(benchmark::State& state, bool feasible, bool dual) {
  const auto map = *tendon::presets::r2_index<double>();
  const auto pool = r2_pool<double>(feasible);
  tendon_test::GlpkTda lp(map.R(), map.w(), kFmin, kFmax);
  if (dual) {
    lp.params().meth = GLP_DUALP;
    lp.params().pricing = GLP_PT_STD;
  }
  std::size_t i = 0;
  double alpha = 0, t = 0, f[4];
  long failures = 0;
  for (auto _ : state) {
    failures += lp.solve(pool[i++ & kMask].data(), alpha, t, f) ? 0 : 1;
    benchmark::DoNotOptimize(alpha);
    benchmark::DoNotOptimize(f);
  }
  state.counters["failures"] = static_cast<double>(failures);
}

void grid_bench(benchmark::State& state, tendon::Algorithm alg) {
  const auto map = *tendon::presets::r2_index<double>();
  const auto tda = *tendon::TensionDistribution3d::create(map, {kFmin, kFmax}, {alg, 3});
  tendon::TensionDistribution3d::Result r;
  long long points = 0;
  for (auto _ : state) {
    for (int a = -50; a <= 100; ++a)
      for (int b = -50; b <= 100; ++b)
        for (int c = -50; c <= 100; ++c) {
          static_cast<void>(tda.solve(Eigen::Vector3d(a * kInLb, b * kInLb, c * kInLb), r));
          benchmark::DoNotOptimize(r);
          ++points;
        }
  }
  state.SetItemsProcessed(points);
}

void subnormal_bench(benchmark::State& state) {
  const auto map = *tendon::presets::r2_index<double>();
  const auto tda = *tendon::TensionDistribution3d::create(map, {kFmin, kFmax});
  auto pool = r2_pool<double>(false);
  for (auto& tau : pool) tau *= 1e-310;
  std::size_t i = 0;
  tendon::TensionDistribution3d::Result r;
  for (auto _ : state) {
    static_cast<void>(tda.solve(pool[i++ & kMask], r));
    benchmark::DoNotOptimize(r);
  }
}

// ---- worst single input of exact

struct Candidate {
  std::string what;
  Eigen::Vector3d tau;
};

// Median of 7 batches of 256 solves of one input [ns per solve].
double time_one(const tendon::TensionDistribution3d& tda, const Eigen::Vector3d& tau) {
  tendon::TensionDistribution3d::Result r;
  double batches[7];
  for (double& b : batches) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < 256; ++k) {
      Eigen::Vector3d x = tau;
      benchmark::DoNotOptimize(x);
      static_cast<void>(tda.solve(x, r));
      benchmark::DoNotOptimize(r);
    }
    b = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / 256.0;
  }
  std::sort(batches, batches + 7);
  return batches[3];
}

Candidate find_worst_exact() {
  const auto map = *tendon::presets::r2_index<double>();
  const auto tda = *tendon::TensionDistribution3d::create(map, {kFmin, kFmax});
  std::vector<Candidate> c;
  const auto feasible = r2_pool<double>(true);
  const auto saturated = r2_pool<double>(false);
  for (std::size_t i = 0; i < 512; ++i) c.push_back({"feasible#" + std::to_string(i), feasible[i]});
  for (std::size_t i = 0; i < 512; ++i) c.push_back({"saturated#" + std::to_string(i), saturated[i]});
  c.push_back({"zero", Eigen::Vector3d::Zero()});
  c.push_back({"subnormal", saturated[0] * 1e-310});
  c.push_back({"tiny", saturated[0] * 1e-300});
  c.push_back({"huge", saturated[0] * 1e300});
  c.push_back({"overflowing", saturated[0] * 1e307});
  c.push_back({"nan", Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 0)});
  c.push_back({"inf", Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0, 0)});
  std::size_t worst = 0;
  double worst_ns = -1;
  double sum = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double ns = time_one(tda, c[i].tau);
    sum += ns;
    if (ns > worst_ns) {
      worst_ns = ns;
      worst = i;
    }
  }
  std::fprintf(stderr, "bench_tda: worst-case scan of exact over %zu inputs: slowest '%s' %.1f ns (mean %.1f ns)\n",
               c.size(), c[worst].what.c_str(), worst_ns, sum / static_cast<double>(c.size()));
  return c[worst];
}

void worst_bench(benchmark::State& state, Eigen::Vector3d tau) {
  const auto map = *tendon::presets::r2_index<double>();
  const auto tda = *tendon::TensionDistribution3d::create(map, {kFmin, kFmax});
  tendon::TensionDistribution3d::Result r;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tau);
    static_cast<void>(tda.solve(tau, r));
    benchmark::DoNotOptimize(r);
  }
}

void register_all() {
  using tendon::Algorithm;
  for (bool feasible : {true, false}) {
    const std::string in = feasible ? "feasible" : "saturated";
    benchmark::RegisterBenchmark(("tda/floor/" + in).c_str(),
                                 [feasible](benchmark::State& s) { floor_bench<double>(s, feasible); });
    benchmark::RegisterBenchmark(("tda/exact/" + in).c_str(), [feasible](benchmark::State& s) {
      solver_bench<double>(s, Algorithm::exact, feasible);
    });
    benchmark::RegisterBenchmark(("tda/paper/" + in).c_str(), [feasible](benchmark::State& s) {
      solver_bench<double>(s, Algorithm::paper, feasible);
    });
    benchmark::RegisterBenchmark(("tda/simplex/" + in).c_str(), [feasible](benchmark::State& s) {
      solver_bench<double>(s, Algorithm::simplex, feasible);
    });
    benchmark::RegisterBenchmark(("tda/glpk/" + in).c_str(),
                                 [feasible](benchmark::State& s) { glpk_bench(s, feasible, false); });
    benchmark::RegisterBenchmark(("tda/glpk_dual/" + in).c_str(),
                                 [feasible](benchmark::State& s) { glpk_bench(s, feasible, true); });
  }
  for (bool feasible : {true, false}) {
    const std::string in = feasible ? "feasible" : "saturated";
    benchmark::RegisterBenchmark(("tda/float/floor/" + in).c_str(),
                                 [feasible](benchmark::State& s) { floor_bench<float>(s, feasible); });
    benchmark::RegisterBenchmark(("tda/float/exact/" + in).c_str(), [feasible](benchmark::State& s) {
      solver_bench<float>(s, Algorithm::exact, feasible);
    });
    benchmark::RegisterBenchmark(("tda/float/paper/" + in).c_str(), [feasible](benchmark::State& s) {
      solver_bench<float>(s, Algorithm::paper, feasible);
    });
    benchmark::RegisterBenchmark(("tda/float/simplex/" + in).c_str(), [feasible](benchmark::State& s) {
      solver_bench<float>(s, Algorithm::simplex, feasible);
    });
  }
  tendon_bench::register_random<1>();
  tendon_bench::register_random<2>();
  tendon_bench::register_random<3>();
  tendon_bench::register_random<4>();
  tendon_bench::register_random<5>();
  tendon_bench::register_random<6>();
  benchmark::RegisterBenchmark("tda/grid/exact", [](benchmark::State& s) {
    grid_bench(s, Algorithm::exact);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("tda/grid/paper", [](benchmark::State& s) {
    grid_bench(s, Algorithm::paper);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("tda/exact/subnormal", subnormal_bench);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  register_all();
  // The scan costs about a second; skip it when a filter excludes it.
  bool want_worst = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--benchmark_filter=", 0) == 0 && a.find("worst") == std::string::npos) want_worst = false;
  }
  if (want_worst) {
    const Candidate worst = find_worst_exact();
    const Eigen::Vector3d tau = worst.tau;
    benchmark::RegisterBenchmark(("tda/exact/worst/" + worst.what).c_str(),
                                 [tau](benchmark::State& s) { worst_bench(s, tau); });
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
