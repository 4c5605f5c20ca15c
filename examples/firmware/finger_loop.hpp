#pragma once
/// \file
/// One 1 kHz control tick on a finger of your own: the joint-space
/// controller (30) in stiffness mode (22), built from the constants that
/// `tendon-sim tune --finger FILE --emit-cpp HEADER` writes (namespace
/// tendon_finger; fingers/two_joint.hpp is fingers/examples/two-joint.json's).
/// Include that header before this one. Host and target code; no I/O, no heap.
/// A finger whose moment arms change with the pose (kArmOrder > 0) runs the
/// controller on them: each tick the map at the measured joint angles.

#include <optional>
#include <type_traits>

#include <tendon/tendon.hpp>

namespace fw {

namespace detail {
/// The arms a FingerLoop follows: nothing for constant arms (the empty base
/// costs no RAM), the checked tendon::PoseMap otherwise.
template <class Arms, bool follows>
struct ArmsOf {};
template <class Arms>
struct ArmsOf<Arms, true> {
  std::optional<Arms> arms_;
};
}  // namespace detail

/// The finger's map, tension distribution and joint-space controller.
template <class S>
class FingerLoop : private detail::ArmsOf<tendon::PoseMap<tendon_finger::kJoints, S, tendon_finger::kArmOrder>,
                                          (tendon_finger::kArmOrder > 0)> {
 public:
  static constexpr int N = tendon_finger::kJoints;
  using Controller = tendon::JointSpaceController<N, S>;
  using Input = typename Controller::Input;
  using Output = typename Controller::Output;
  using Reference = typename Controller::Reference;
  using Arms = tendon::PoseMap<N, S, tendon_finger::kArmOrder>;
  static constexpr bool kFollowsPose = tendon_finger::kArmOrder > 0;

  /// Builds map, tension distribution and controller from the header's R,
  /// limits and configuration (every field); false if any was refused.
  bool init() noexcept {
    Eigen::Matrix<S, N, N + 1> r;
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N + 1; ++i) r(j, i) = tendon_finger::kR_as<S>[j][i];
    controller_ = Controller::create(r, {S(tendon_finger::kFMin), S(tendon_finger::kFMax)},
                                     tendon_finger::joint_space_config<S>());
    if constexpr (kFollowsPose) {
      typename Arms::JointVector lo, hi;
      for (int j = 0; j < N; ++j) {
        lo(j) = tendon_finger::kQMin_as<S>[j];
        hi(j) = tendon_finger::kQMax_as<S>[j];
      }
      this->arms_ = Arms::create(tendon_finger::arm_coefficients<S>(), lo, hi);
      if (!this->arms_) return false;
    }
    return controller_.has_value();
  }

  /// One tick on the readings `in` towards `ref`; the motor voltages in out.u.
  tendon::ControlStatus tick(const Input& in, const Reference& ref, Output& out) noexcept {
    if (!controller_) {
      out = Output{};
      return tendon::ControlStatus::reference_fault;
    }
    if constexpr (kFollowsPose) {
      return controller_->update(*this->arms_, in, ref, out);
    } else {
      return controller_->update(in, ref, out);
    }
  }

  /// The moment arms the controller follows (kFollowsPose only).
  template <bool F = kFollowsPose, class = std::enable_if_t<F>>
  const Arms& arms() const noexcept {
    return *this->arms_;
  }

  const Controller& controller() const noexcept { return *controller_; }
  Controller& controller() noexcept { return *controller_; }

 private:
  std::optional<Controller> controller_;
};

}  // namespace fw
