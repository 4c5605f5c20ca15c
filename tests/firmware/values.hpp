#pragma once
/// \file
/// One fixed order in which the firmware self-test and the host generator
/// walk the results they compare: the host writes the values in this order
/// into a generated header, the target recomputes them and checks each one
/// against its counterpart. Shared by host and target code; no I/O here.

#include <tendon/tendon.hpp>

namespace fw {

/// What a value is, which selects its comparison tolerance.
enum class Kind {
  exact,    ///< a count: must be equal
  status,   ///< a SolveStatus or ControlStatus, visited after its alpha: must be
            ///< equal, except ok (0) against scaled (1) when both alphas are 1 to
            ///< within rounding (the boundary alpha == 1 is rounding-sensitive)
  unit,     ///< dimensionless, of order 1 (W, alpha)
  inverse,  ///< entries of R^+ and P^-1 [1/m], of order 100
  tension,  ///< tendon tension [N], up to f_max
  torque,   ///< joint torque [N·m]
  command,  ///< motor command u [V], up to u_max
};

/// Calls sink(name, index, kind, value) for every value of the map that the
/// target must reproduce.
template <class S, class Sink>
void visit_map(const tendon::TendonMap<3, S>& map, Sink&& sink) {
  for (int i = 0; i < 4; ++i) sink("map.W", i, Kind::unit, map.W()(i));
  for (int i = 0; i < 16; ++i) sink("map.P_inverse", i, Kind::inverse, map.P_inverse()(i % 4, i / 4));
  for (int i = 0; i < 12; ++i) sink("map.pseudo_inverse", i, Kind::inverse, map.pseudo_inverse()(i % 4, i / 4));
  sink("map.w_ratio", 0, Kind::unit, map.w_ratio());
}

/// Calls sink(...) for every value of one tension distribution result and its status.
/// The simplex's pivot count is left out: the R2 map has w_3 = w_4, and on
/// torques with symmetric structure (pure flexion, say) its ratio test meets
/// ties that host and target rounding break differently; the solution is
/// the same, the pivot count may not be. Algorithm 2's iteration count is
/// compared: it is part of what the paper specifies.
template <class S, class Sink>
void visit_tda(tendon::Algorithm algorithm, const tendon::TdaResult<3, S>& r, tendon::SolveStatus status, Sink&& sink) {
  for (int i = 0; i < 4; ++i) sink("tda.f", i, Kind::tension, r.f(i));
  sink("tda.alpha", 0, Kind::unit, r.alpha);
  sink("tda.t", 0, Kind::tension, r.t);
  if (algorithm != tendon::Algorithm::simplex) sink("tda.iterations", 0, Kind::exact, static_cast<S>(r.iterations));
  sink("tda.status", 0, Kind::status, static_cast<S>(static_cast<int>(status)));
}

/// Calls sink(...) for every value of one controller tick and its status.
template <class S, class Sink>
void visit_tick(const tendon::ControllerOutput<3, S>& out, tendon::ControlStatus status, Sink&& sink) {
  for (int i = 0; i < 4; ++i) sink("tick.u", i, Kind::command, out.u(i));
  for (int i = 0; i < 4; ++i) sink("tick.f_d", i, Kind::tension, out.f_d(i));
  for (int i = 0; i < 3; ++i) sink("tick.tau_d", i, Kind::torque, out.tau_d(i));
  sink("tick.alpha", 0, Kind::unit, out.tda.alpha);
  sink("tick.t", 0, Kind::tension, out.tda.t);
  sink("tick.saturated", 0, Kind::exact, static_cast<S>(out.saturated));
  sink("tick.status", 0, Kind::status, static_cast<S>(static_cast<int>(status)));
}

}  // namespace fw
