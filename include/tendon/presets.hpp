#pragma once
/// \file
/// Tendon maps of real fingers, in metres.

#include "tendon/tendon_map.hpp"

namespace tendon::presets {

/// R of the Robonaut 2 index finger, (18) of the paper, converted from cm
/// to m. Rows: yaw, proximal pitch, medial pitch (the distal joint is
/// linked to the medial one). Columns: the four tendons.
template <class Scalar = double>
typename TendonMap<3, Scalar>::RMatrix r2_index_radii() noexcept {
  typename TendonMap<3, Scalar>::RMatrix r;
  // One row per joint.
  // clang-format off
  r << Scalar(0.0038), Scalar(0.0038), Scalar(-0.0038), Scalar(-0.0038),
       Scalar(0.0067), Scalar(-0.0050), Scalar(0.0067), Scalar(-0.0050),
       Scalar(0.0), Scalar(0.0), Scalar(0.0050), Scalar(-0.0050);
  // clang-format on
  return r;
}

/// The R2 index finger map. (18) is tendon-controllable, so this always
/// holds a value; callers on a target may still check it.
template <class Scalar = double>
std::optional<TendonMap<3, Scalar>> r2_index() noexcept {
  return TendonMap<3, Scalar>::create(r2_index_radii<Scalar>());
}

}  // namespace tendon::presets
