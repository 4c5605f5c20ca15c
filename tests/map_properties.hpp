#pragma once
// Randomized properties of TendonMap<N, S>, one function per property and
// shape, run by the typed suites of test_map.cpp (RandomMapTest,
// RejectedMapTest) over N = 1..6 in float and double.
//
// Where the time goes: a shape's code is the library's map for that shape
// and the few calls the property makes on it; the comparisons, done in
// double anyway, take dynamic-size matrices and are the same code for
// every shape. So the per-shape half (map_shapes.cpp) is compiled once per
// N, each object holding both scalars, and the shape-free half
// (map_properties.cpp) once for all: no translation unit instantiates
// every shape.

#include <Eigen/Core>

namespace tendon_test::map_properties {

// ---------------------------------------------------------------- per shape (map_shapes.cpp)

template <int N, class S>
void recovers_the_null_space_and_identities();
template <int N, class S>
void space_maps_are_consistent();
template <int N, class S>
void construction_and_maps_do_not_allocate();
template <int N, class S>
void non_finite_is_refused();
template <int N, class S>
void rank_deficient_is_refused();
template <int N, class S>
void mixed_sign_null_space_is_refused();

// ---------------------------------------------------------------- shape-free (map_properties.cpp)

/// A map's members in double.
struct MapView {
  Eigen::MatrixXd R, W, P, P_inverse, pseudo_inverse;
  double w_ratio = 0.0;
  double w_min = 0.0;  ///< min W, in the map's own scalar (cast exactly)
};

/// Tolerance on unit-scale quantities: the map is computed through R R^T,
/// so errors grow with the square of the condition number (at most 30 in
/// these tests). eps is the map's scalar's epsilon.
double unit_tol(double eps, double cond);

/// The map of a drawn R (its null vector w and condition known by
/// construction, w_ratio = max w / min w in the map's scalar): W is w,
/// R W^T = 0, P P^-1 = I, R R^+ = I, and the existence ratio of (15).
void expect_null_space_and_identities(const MapView& map, const Eigen::VectorXd& w, double w_ratio, double condition,
                                      double eps, int c);

}  // namespace tendon_test::map_properties
