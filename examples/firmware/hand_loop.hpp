#pragma once
/// \file
/// One 1 kHz tick of a whole hand's fingers on one core: two 3-joint
/// fingers (the R2 index map (18), the gains of r2_finger.hpp) and a
/// 4-joint thumb (fingers/examples/thumb.json, its constants from
/// `tendon-sim tune --finger fingers/examples/thumb.json --emit-cpp
/// fingers/thumb.hpp --emit-namespace thumb_finger`), each under the
/// joint-space law (30) in stiffness mode with the exact TDA, the law as
/// the paper wrote it (no tension floor), in the image's scalar. Include
/// fingers/thumb.hpp before this file. Host and target code; no I/O, no heap.

#include <optional>

#include <tendon/tendon.hpp>

#include "r2_finger.hpp"

namespace fw {

template <class S>
class HandLoop {
 public:
  static constexpr int kThumb = thumb_finger::kJoints;
  using Finger = tendon::JointSpaceController<3, S>;
  using Thumb = tendon::JointSpaceController<kThumb, S>;

  /// Builds the three controllers; false if any was refused.
  bool init() noexcept {
    const auto map = tendon::presets::r2_index<S>();
    if (!map) return false;
    const auto tda = tendon::TensionDistribution<3, S>::create(*map, r2_limits<S>());
    if (!tda) return false;
    index_ = Finger::create(*tda, r2_joint_config<S>());
    middle_ = Finger::create(*tda, r2_joint_config<S>());
    Eigen::Matrix<S, kThumb, kThumb + 1> r;
    for (int j = 0; j < kThumb; ++j)
      for (int i = 0; i < kThumb + 1; ++i) r(j, i) = kConstants.r[j][i];
    const auto thumb_map = tendon::TendonMap<kThumb, S>::create(r);
    if (!thumb_map) return false;
    const auto thumb_tda =
        tendon::TensionDistribution<kThumb, S>::create(*thumb_map, {S(thumb_finger::kFMin), S(thumb_finger::kFMax)});
    if (!thumb_tda) return false;
    typename Thumb::Config c;
    for (int j = 0; j < kThumb; ++j) {
      c.gains.kp(j) = kConstants.kp[j];
      c.stiffness.k(j) = kConstants.stiffness[j];
    }
    c.gains.kp_internal = S(thumb_finger::kJointKpInternal);
    c.gains.kd = S(thumb_finger::kJointKd);
    c.safety.u_max = S(thumb_finger::kUMax);
    c.dt = S(thumb_finger::kDt);
    thumb_ = Thumb::create(*thumb_tda, c);
    return index_.has_value() && middle_.has_value() && thumb_.has_value();
  }

  /// The readings, references and outputs of one tick, per finger.
  struct Tick {
    typename Finger::Input index_in, middle_in;
    typename Thumb::Input thumb_in;
    typename Finger::Reference index_ref, middle_ref;
    typename Thumb::Reference thumb_ref;
    typename Finger::Output index_out, middle_out;
    typename Thumb::Output thumb_out;
    tendon::ControlStatus status[3] = {};
  };

  /// One tick of all three fingers.
  void tick(Tick& t) noexcept {
    t.status[0] = index_tick(t);
    t.status[1] = middle_tick(t);
    t.status[2] = thumb_tick(t);
  }
  tendon::ControlStatus index_tick(Tick& t) noexcept { return index_->update(t.index_in, t.index_ref, t.index_out); }
  tendon::ControlStatus middle_tick(Tick& t) noexcept {
    return middle_->update(t.middle_in, t.middle_ref, t.middle_out);
  }
  tendon::ControlStatus thumb_tick(Tick& t) noexcept { return thumb_->update(t.thumb_in, t.thumb_ref, t.thumb_out); }

  const Finger& index() const noexcept { return *index_; }
  const Thumb& thumb() const noexcept { return *thumb_; }

 private:
  // The thumb's arrays in S, converted at compile time (a conversion of
  // the double constants at run time would be a soft-float call on the M4F).
  struct Constants {
    S r[kThumb][kThumb + 1];
    S kp[kThumb];
    S stiffness[kThumb];
  };
  static constexpr Constants constants() noexcept {
    Constants c{};
    for (int j = 0; j < kThumb; ++j) {
      for (int i = 0; i < kThumb + 1; ++i) c.r[j][i] = thumb_finger::kR_as<S>[j][i];
      c.kp[j] = S(thumb_finger::kJointKp[j]);
      c.stiffness[j] = S(thumb_finger::kStiffness[j]);
    }
    return c;
  }
  static constexpr Constants kConstants = constants();

  std::optional<Finger> index_, middle_;
  std::optional<Thumb> thumb_;
};

}  // namespace fw
