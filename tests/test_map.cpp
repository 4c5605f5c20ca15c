// Properties of TendonMap: the R2 index finger against the paper's figures,
// random maps N = 1..6 in float and double against a null space known by
// construction, refusal of bad maps, maps at the edges of the
// floating-point range, and no heap allocation anywhere.
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <tendon/presets.hpp>
#include <tendon/tendon_map.hpp>

#include "test_shapes.hpp"  // generated: TENDON_TEST_SHAPES_OF
#include "instances.hpp"
#include "map_properties.hpp"

namespace {

using tendon::MapStatus;
using tendon::TendonMap;

// ---------------------------------------------------------------- R2 index

TEST(R2IndexMap, MatchesNullSpaceOfEquation19) {
  const auto map = tendon::presets::r2_index<double>();
  ASSERT_TRUE(map.has_value());
  const Eigen::RowVector4d w19(0.347, 0.632, 0.490, 0.490);  // (19), three decimals
  EXPECT_LT((map->W() - w19).cwiseAbs().maxCoeff(), 1e-3) << map->W();
}

TEST(R2IndexMap, RadiiAreEquation18InMetres) {
  const auto r = tendon::presets::r2_index_radii<double>();
  EXPECT_DOUBLE_EQ(r(0, 0), 0.38e-2);
  EXPECT_DOUBLE_EQ(r(1, 1), -0.50e-2);
  EXPECT_DOUBLE_EQ(r(2, 2), 0.50e-2);
  EXPECT_DOUBLE_EQ(r(2, 0), 0.0);
}

TEST(R2IndexMap, IdentitiesHold) {
  const auto map = tendon::presets::r2_index<double>();
  ASSERT_TRUE(map.has_value());
  EXPECT_LT((map->R() * map->W().transpose()).norm(), 1e-15);
  EXPECT_NEAR(map->W().norm(), 1.0, 1e-14);
  EXPECT_LT((map->P() * map->P_inverse() - Eigen::Matrix4d::Identity()).norm(), 1e-13);
  EXPECT_LT((map->R() * map->pseudo_inverse() - Eigen::Matrix3d::Identity()).norm(), 1e-13);
  EXPECT_LT((map->RRt() - map->R() * map->R().transpose()).norm(), 1e-18);
}

TEST(R2IndexMap, ExistenceRatioOfCondition15) {
  const auto map = tendon::presets::r2_index<double>();
  ASSERT_TRUE(map.has_value());
  // max w / min w = 0.632 / 0.347 = 1.82 with the rounded (19).
  EXPECT_NEAR(map->w_ratio(), 1.819, 1e-3);
  // The paper: "a solution always exists given f_max > 16 N" for f_min = 8.9 N.
  EXPECT_NEAR(map->min_f_max(8.9), 16.2, 0.05);
  EXPECT_GT(map->min_f_max(8.9), 16.0);
}

TEST(R2IndexMap, FloatAgreesWithDouble) {
  const auto md = tendon::presets::r2_index<double>();
  const auto mf = tendon::presets::r2_index<float>();
  ASSERT_TRUE(md && mf);
  EXPECT_LT((mf->W().cast<double>() - md->W()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((mf->P_inverse().cast<double>() - md->P_inverse()).cwiseAbs().maxCoeff(),
            1e-6 * md->P_inverse().cwiseAbs().maxCoeff() * 10);
}

// ---------------------------------------------------------------- random maps

// The bodies are in map_shapes.cpp, compiled once per N (map_properties.hpp).
template <int N, class Scalar>
struct Shape {
  static constexpr int n = N;
  using scalar = Scalar;
};

template <class T>
class RandomMapTest : public ::testing::Test {};

using Shapes = ::testing::Types<TENDON_TEST_SHAPES_OF(double), TENDON_TEST_SHAPES_OF(float)>;
TYPED_TEST_SUITE(RandomMapTest, Shapes);

namespace props = tendon_test::map_properties;

TYPED_TEST(RandomMapTest, RecoversTheNullSpaceAndIdentities) {
  props::recovers_the_null_space_and_identities<TypeParam::n, typename TypeParam::scalar>();
}

TYPED_TEST(RandomMapTest, SpaceMapsAreConsistent) {
  props::space_maps_are_consistent<TypeParam::n, typename TypeParam::scalar>();
}

TYPED_TEST(RandomMapTest, ConstructionAndMapsDoNotAllocate) {
  props::construction_and_maps_do_not_allocate<TypeParam::n, typename TypeParam::scalar>();
}

// ---------------------------------------------------------------- refusals

template <class T>
class RejectedMapTest : public ::testing::Test {};
TYPED_TEST_SUITE(RejectedMapTest, Shapes);

TYPED_TEST(RejectedMapTest, NonFiniteIsRefused) {
  props::non_finite_is_refused<TypeParam::n, typename TypeParam::scalar>();
}

TYPED_TEST(RejectedMapTest, RankDeficientIsRefused) {
  props::rank_deficient_is_refused<TypeParam::n, typename TypeParam::scalar>();
}

TYPED_TEST(RejectedMapTest, MixedSignNullSpaceIsRefused) {
  props::mixed_sign_null_space_is_refused<TypeParam::n, typename TypeParam::scalar>();
}

TEST(RejectedMap, ZeroNullSpaceElementIsRefused) {
  // Tendon 3 alone drives joint 2: w_3 = 0, so no preload can keep it taut
  // without a torque on that joint.
  Eigen::Matrix<double, 2, 3> r;
  r << 0.01, -0.01, 0.0, 0.0, 0.0, 0.01;
  tendon::MapStatus st = tendon::MapStatus::ok;
  EXPECT_FALSE(tendon::TendonMap<2>::create(r, &st).has_value());
  EXPECT_EQ(st, tendon::MapStatus::not_tendon_controllable);
}

TEST(MapStatus, EveryValueHasAName) {
  for (auto s : {MapStatus::ok, MapStatus::not_finite, MapStatus::rank_deficient, MapStatus::not_tendon_controllable,
                 MapStatus::out_of_range}) {
    EXPECT_STRNE(tendon::to_string(s), "unknown");
  }
}

TEST(R2IndexMap, SignOfWIsFixedPositive) {
  // Negating R negates nothing in the null space: W stays all-positive.
  auto r = tendon::presets::r2_index_radii<double>();
  const auto a = TendonMap<3>::create(r);
  const auto b = TendonMap<3>::create(-r);
  ASSERT_TRUE(a && b);
  EXPECT_LT((a->W() - b->W()).norm(), 1e-14);
}

// ---------------------------------------------------------------- bad input
// Maps at the edges of the floating-point range: refused by name, or
// accepted with finite members and the same null space.

TEST(MapBadInput, ExtremeMagnitudesAreRefusedOrGiveAFiniteMap) {
  using Map = tendon::TendonMap<3, double>;
  const auto r2 = tendon::presets::r2_index_radii<double>();
  const auto w_ref = tendon::presets::r2_index<double>()->W();
  // R is scale-free: any scale whose R R^T stays a normal number gives the
  // same W. (R R^T ~ 1e-5 s^2 for R2.)
  // assign() (the per-pose closed form) refuses and accepts the same.
  auto moved = *Map::create(r2);
  for (double s : {1e-140, 1e-100, 1e-10, 1e10, 1e100, 1e150}) {
    MapStatus st = MapStatus::not_finite;
    const auto map = Map::create(r2 * s, &st);
    ASSERT_TRUE(map.has_value()) << s << ": " << tendon::to_string(st);
    EXPECT_LT((map->W() - w_ref).cwiseAbs().maxCoeff(), 1e-12) << s;
    ASSERT_EQ(moved.assign(r2 * s), MapStatus::ok) << s;
    EXPECT_LT((moved.W() - w_ref).cwiseAbs().maxCoeff(), 1e-12) << s;
  }
  // Scales whose R R^T overflows or underflows are refused, never accepted
  // with infinities or zeros inside.
  for (double s : {1e160, 1e200, 1e305, 1e-165, 1e-200, 1e-320}) {
    MapStatus st = MapStatus::ok;
    const auto map = Map::create(r2 * s, &st);
    if (map) {
      ADD_FAILURE() << s << " accepted";
      continue;
    }
    EXPECT_EQ(st, MapStatus::out_of_range) << s;
    EXPECT_EQ(moved.assign(r2 * s), MapStatus::out_of_range) << s;
  }
  // Entries at the ends of the range.
  for (double v : {std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min(),
                   std::numeric_limits<double>::min()}) {
    Map::RMatrix r = r2;
    r(1, 2) = v;
    MapStatus st = MapStatus::ok;
    const auto map = Map::create(r, &st);
    EXPECT_STRNE(tendon::to_string(st), "unknown");
    if (map) {
      EXPECT_TRUE(map->P().allFinite() && map->P_inverse().allFinite() && map->pseudo_inverse().allFinite());
      EXPECT_GT(map->W().minCoeff(), 0.0);
    }
    EXPECT_EQ(moved.assign(r), st) << v;
    EXPECT_TRUE(moved.P().allFinite() && moved.P_inverse().allFinite() && moved.pseudo_inverse().allFinite());
    EXPECT_GT(moved.W().minCoeff(), 0.0);
  }
  Map::RMatrix all_max = Map::RMatrix::Constant(std::numeric_limits<double>::max());
  EXPECT_NE(Map::check(all_max), MapStatus::ok);
  EXPECT_EQ(moved.assign(all_max), Map::check(all_max));
  EXPECT_EQ(Map::check(Map::RMatrix::Constant(std::numeric_limits<double>::quiet_NaN())), MapStatus::not_finite);
  EXPECT_EQ(moved.assign(Map::RMatrix::Constant(std::numeric_limits<double>::quiet_NaN())), MapStatus::not_finite);
}

// Maps whose R R^T is a normal number but whose LDL^T pivots (smaller by
// about cond(R)^2) would not be: create() works on R scaled by a power of
// two, so W and R^+ are as accurate as for the same map in metres.
template <class S>
void expect_scale_free(const typename tendon::TendonMap<3, S>::RMatrix& r, double tol) {
  using Map = tendon::TendonMap<3, S>;
  const auto ref = Map::create(r);
  ASSERT_TRUE(ref.has_value());
  const S row = std::sqrt(r.rowwise().squaredNorm().maxCoeff());
  const S lo = std::sqrt(std::numeric_limits<S>::min());
  const S hi = std::sqrt(std::numeric_limits<S>::max() / S(4));
  for (S target : {S(1.01) * lo, S(8) * lo, S(1e3) * lo, S(0.9) * hi, S(1e-3) * hi}) {
    const S s = target / row;
    MapStatus st = MapStatus::ok;
    const auto map = Map::create(r * s, &st);
    ASSERT_TRUE(map.has_value()) << "largest row norm " << target << ": " << tendon::to_string(st);
    EXPECT_LT((map->W() - ref->W()).cwiseAbs().maxCoeff(), tol) << target;
    const auto pinv = (map->pseudo_inverse() * s).eval();
    EXPECT_LT((pinv - ref->pseudo_inverse()).cwiseAbs().maxCoeff(), tol * ref->pseudo_inverse().cwiseAbs().maxCoeff())
        << target;
    EXPECT_TRUE(map->RRt().allFinite() && map->P_inverse().allFinite()) << target;
    // assign()'s closed form on the same scaled map.
    auto moved = *ref;
    ASSERT_EQ(moved.assign(r * s), MapStatus::ok) << target;
    EXPECT_LT((moved.W() - ref->W()).cwiseAbs().maxCoeff(), tol) << target;
    EXPECT_LT(((moved.pseudo_inverse() * s).eval() - ref->pseudo_inverse()).cwiseAbs().maxCoeff(),
              tol * ref->pseudo_inverse().cwiseAbs().maxCoeff())
        << target;
  }
  // Just outside the normal range of R R^T: refused by name.
  for (S target : {S(0.99) * lo, S(2.01) * std::sqrt(std::numeric_limits<S>::max())}) {
    MapStatus st = MapStatus::ok;
    EXPECT_FALSE(Map::create(r * (target / row), &st).has_value()) << target;
    EXPECT_EQ(st, MapStatus::out_of_range) << target;
    auto moved = *ref;
    EXPECT_EQ(moved.assign(r * (target / row)), MapStatus::out_of_range) << target;
  }
}

TEST(MapBadInput, TinyAndHugeMapsKeepTheirNullSpaceAndPseudoInverse) {
  const auto r2 = tendon::presets::r2_index_radii<double>();
  expect_scale_free<double>(r2, 1e-12);
  // An ill-conditioned one (cond(R) about 114, null vector (0.55, 0.56,
  // 0.52, 0.32)): its smallest pivot is about 1e4 times below its largest.
  tendon::TendonMap<3, double>::RMatrix ill;
  ill << 1.0, -1.0, 0.02, 0.01,  //
      1.0, -0.97, 0.0, -0.01,    //
      0.0, 0.5, -0.6, 0.1;
  expect_scale_free<double>(ill, 1e-10);
  expect_scale_free<float>(tendon::presets::r2_index_radii<float>(), 1e-5);
}

// The power of two assign() scales by, from the bits: std::frexp's.
template <class S>
void expect_inverse_binade_is_frexps() {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> e(-120.0, 120.0), m(0.5, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const S x = static_cast<S>(std::ldexp(m(rng), static_cast<int>(e(rng))));
    int ex = 0;
    static_cast<void>(std::frexp(x, &ex));
    ASSERT_EQ(tendon::detail::inverse_binade(x), std::ldexp(S(1), -ex)) << x;
  }
  for (S x : {S(1), S(0.5), std::nextafter(S(1), S(0)), std::numeric_limits<S>::min(),
              std::numeric_limits<S>::max() / S(8)}) {  // 2^-e normal: x below 2^(max_exponent - 2)
    int ex = 0;
    static_cast<void>(std::frexp(x, &ex));
    EXPECT_EQ(tendon::detail::inverse_binade(x), std::ldexp(S(1), -ex)) << x;
  }
}

TEST(MapBadInput, InverseBinadeIsThePowerOfTwoOfFrexp) {
  expect_inverse_binade_is_frexps<float>();
  expect_inverse_binade_is_frexps<double>();
}

TEST(MapBadInput, FloatMapAtTheEdgesOfItsRange) {
  using Map = tendon::TendonMap<3, float>;
  const auto r2 = tendon::presets::r2_index_radii<float>();
  for (float s : {1e-12f, 1e12f}) EXPECT_EQ(Map::check(r2 * s), MapStatus::ok) << s;
  for (float s : {1e22f, 1e-22f}) EXPECT_NE(Map::check(r2 * s), MapStatus::ok) << s;
  Map::RMatrix r = r2;
  r(0, 0) = std::numeric_limits<float>::infinity();
  EXPECT_EQ(Map::check(r), MapStatus::not_finite);
}

}  // namespace
