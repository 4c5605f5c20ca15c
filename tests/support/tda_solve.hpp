#pragma once
// One solve of a tension distribution as a value: the status solve()
// returns beside the result it writes, for tests that look at both.
//   const auto [status, r] = tendon_test::solve(*tda, tau);

#include <tendon/status.hpp>

namespace tendon_test {

template <class Tda>
struct Solved {
  tendon::SolveStatus status = tendon::SolveStatus::invalid_input;
  typename Tda::Result result{};
};

template <class Tda>
Solved<Tda> solve(const Tda& tda, const typename Tda::JointVector& tau) {
  Solved<Tda> s;
  s.status = tda.solve(tau, s.result);
  return s;
}

}  // namespace tendon_test
