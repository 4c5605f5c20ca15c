#pragma once
/// \file
/// Status values of the library. Errors are values, never exceptions.
/// Configuration errors (a bad map, bad limits) are kept apart from the
/// per-cycle outcomes of a solve or a controller tick.

namespace tendon {

/// Why a tendon map was accepted or refused (section 4 of the paper).
enum class MapStatus {
  ok,                       ///< full row rank, null space all-positive
  not_finite,               ///< R holds a NaN or an infinity
  rank_deficient,           ///< R is not full row rank
  not_tendon_controllable,  ///< the null space of R has no all-positive vector (Kobayashi et al. 1998)
  out_of_range,             ///< R R^T leaves Scalar's normal range: radii above ~1e154 m or below ~1e-154 m in double (1e19, 1e-19 m in float)
};

/// Human-readable name of a MapStatus (static storage, never null).
constexpr const char* to_string(MapStatus s) noexcept {
  switch (s) {
    case MapStatus::ok: return "ok";
    case MapStatus::not_finite: return "not_finite";
    case MapStatus::rank_deficient: return "rank_deficient";
    case MapStatus::not_tendon_controllable: return "not_tendon_controllable";
    case MapStatus::out_of_range: return "out_of_range";
  }
  return "unknown";
}

}  // namespace tendon
