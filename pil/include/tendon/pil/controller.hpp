#pragma once
/// \file
/// The controller a processor-in-the-loop target runs, built from the
/// host's Config (protocol.hpp): both ends of a PIL run build it, the
/// target to run it and the host for its float reference run. Host and
/// target code; no heap, no exceptions.

#include <cstdint>
#include <optional>
#include <tuple>
#include <type_traits>
#include <utility>

#include "tendon/controller.hpp"
#include "tendon/joint_space_controller.hpp"
#include "tendon/pil/protocol.hpp"
#include "tendon/pose_map.hpp"
#include "tendon/settings_schema.hpp"
#include "tendon/status.hpp"
#include "tendon/tendon_map.hpp"
#include "tendon/tendon_space_controller.hpp"
#include "tendon/tension_distribution.hpp"

namespace tendon::pil {

namespace detail {
// The values a member of type T takes in Config::settings.
template <class T>
constexpr int values_of() noexcept {
  if constexpr (std::is_enum_v<T> || std::is_arithmetic_v<T>) {
    return 1;
  } else {
    return T::RowsAtCompileTime;
  }
}
}  // namespace detail

/// The values a law's configuration `Cfg` (a tendon::ControllerConfig)
/// takes in Config::settings.
template <class Cfg>
constexpr int settings_values() noexcept {
  return std::apply(
      [](const auto&... f) {
        return (0 + ... + detail::values_of<std::remove_reference_t<decltype(f.get(std::declval<Cfg&>()))>>());
      },
      kFields<Cfg>);
}

static_assert(settings_values<typename JointSpaceController<kMaxJoints, float>::Config>() <= kMaxSettings &&
                  settings_values<typename TendonSpaceController<kMaxJoints, float>::Config>() <= kMaxSettings,
              "Config::settings holds either law's configuration at kMaxJoints");

/// Writes a law's configuration (either scalar type) into c.settings, the
/// values of its table in the table's order, in float.
template <class Cfg>
void pack(const Cfg& k, Config& c) noexcept {
  int at = 0;
  tendon::for_each_field(k, [&](const FieldInfo&, const auto& v) {
    using T = std::decay_t<decltype(v)>;
    if constexpr (std::is_enum_v<T>) {
      c.settings[at++] = static_cast<float>(static_cast<int>(v));
    } else if constexpr (std::is_arithmetic_v<T>) {
      c.settings[at++] = static_cast<float>(v);
    } else {
      for (Eigen::Index j = 0; j < v.size(); ++j) c.settings[at++] = static_cast<float>(v(j));
    }
  });
  c.settings_count = static_cast<std::uint8_t>(at);
  static_assert(settings_values<Cfg>() <= kMaxSettings, "the configuration fits Config::settings");
}

/// Reads a law's configuration from c.settings (pack()'s order); false
/// unless c holds exactly this configuration's values and every choice is
/// one of its enumerators.
template <class Cfg>
bool unpack(const Config& c, Cfg& k) noexcept {
  if (c.settings_count != settings_values<Cfg>()) return false;
  using Scalar = std::decay_t<decltype(k.dt)>;
  int at = 0;
  bool ok = true;
  tendon::for_each_field(k, [&](const FieldInfo&, auto& v) {
    using T = std::decay_t<decltype(v)>;
    if constexpr (std::is_enum_v<T>) {
      const float x = c.settings[at++];
      const bool small = x >= 0.0F && x < 256.0F;  // NaN fails too; the cast is then defined
      const int e = small ? static_cast<int>(x) : 0;
      v = static_cast<T>(e);
      ok = ok && small && static_cast<float>(e) == x && !tendon::detail::same_name(to_string(v), "unknown");
    } else if constexpr (std::is_arithmetic_v<T>) {
      v = static_cast<Scalar>(c.settings[at++]);
    } else {
      for (Eigen::Index j = 0; j < v.size(); ++j) v(j) = static_cast<Scalar>(c.settings[at++]);
    }
  });
  return ok;
}

/// The controller a PIL image runs, built from a Config: the map, its
/// exact TDA and the law, in float, and the moment arms at the measured
/// pose each tick where the Config's arms change with it. The host's float
/// reference run builds the same from the same Config and Arms, so both
/// run the same code on the same numbers.
template <int N>
class Controller {
 public:
  using Scalar = float;
  using Joint = JointSpaceController<N, float>;
  using Tendon = TendonSpaceController<N, float>;
  using Input = ControllerInput<N, float>;
  using Reference = ControllerReference<N, float>;
  using Output = ControllerOutput<N, float>;
  using Tda = TensionDistribution<N, float>;
  using PoseArms = PoseMap<N, float, kMaxArmOrder>;

  /// Builds it; nothing, and why in `status` (and the library's code in
  /// `detail`), if the map, the limits or the configuration is refused.
  /// `terms`: c.arm_order Arms, terms 1..c.arm_order in order (where the
  /// arms change with the pose).
  static std::optional<Controller> create(const Config& c, ConfigStatus& status, std::uint8_t& detail,
                                          const Arms* terms = nullptr) noexcept {
    Controller out;
    status = out.configure(c, detail, terms);
    if (status != ConfigStatus::ok) return std::nullopt;
    return out;
  }

  /// Builds it in place (a target's stack need not hold a second copy);
  /// on a refusal it holds no controller and update() must not be called.
  /// With c.arm_order > 0 the arms are checked over their joint range as
  /// tendon::PoseMap::create() does (map_refused, the MapStatus in
  /// `detail`) and the limits against (15) over it (tda_refused).
  ConfigStatus configure(const Config& c, std::uint8_t& detail, const Arms* terms = nullptr) noexcept {
    detail = 0;
    joint_.reset();
    tendon_.reset();
    arms_.reset();
    return build(c, detail, terms);
  }
  bool ready() const noexcept { return joint_.has_value() || tendon_.has_value(); }

  /// One tick of the law; on the moment arms at the measured pose where
  /// they change with it (the library's update(arms, ...)).
  ControlStatus update(const Input& in, const Reference& ref, Output& out) noexcept {
    return arms_ ? update_at_pose(in, ref, out) : update_constant(in, ref, out);
  }
  /// update() where the arms are constant (arms() empty): the law on its map.
  ControlStatus update_constant(const Input& in, const Reference& ref, Output& out) noexcept {
    return joint_ ? joint_->update(in, ref, out) : tendon_->update(in, ref, out);
  }
  /// update() where they change with the pose (arms() holds them).
  ControlStatus update_at_pose(const Input& in, const Reference& ref, Output& out) noexcept {
    return joint_ ? joint_->update(*arms_, in, ref, out) : tendon_->update(*arms_, in, ref, out);
  }
  /// The moment arms it follows; nothing where they are constant.
  const std::optional<PoseArms>& arms() const noexcept { return arms_; }
  const Tda& tda() const noexcept { return joint_ ? joint_->tda() : tendon_->tda(); }
  /// The tensions [N] it asks for at rest (the law's preload_tensions()).
  Eigen::Matrix<float, N + 1, 1> preload_tensions() const noexcept {
    return joint_ ? joint_->preload_tensions() : tendon_->preload_tensions();
  }
  /// The law's control period [s].
  float dt() const noexcept { return joint_ ? joint_->config().dt : tendon_->config().dt; }
  const FloorSettings<float>& floor() const noexcept {
    return joint_ ? joint_->config().floor : tendon_->config().floor;
  }
  const TensionLoopSettings<float>& tension() const noexcept {
    return joint_ ? joint_->config().tension : tendon_->config().tension;
  }
  const StiffnessSettings<N, float>& stiffness() const noexcept {
    return joint_ ? joint_->config().stiffness : tendon_->config().stiffness;
  }

 private:
  // Builds into the cleared controller; it keeps the arms only with a law.
  ConfigStatus build(const Config& c, std::uint8_t& detail, const Arms* terms) noexcept {
    if (c.n != N) return ConfigStatus::joints_not_supported;
    Eigen::Matrix<float, N, N + 1> r;
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N + 1; ++i) r(j, i) = c.r[j][i];
    if (c.arm_order > kMaxArmOrder) return ConfigStatus::bad_message;
    std::optional<PoseArms> arms;
    if (c.arm_order > 0) {
      if (terms == nullptr) return ConfigStatus::arms_missing;
      typename PoseArms::Coefficients coef;
      for (auto& m : coef) m.setZero();
      coef[0] = r;
      typename PoseArms::JointVector lo, hi;
      for (int j = 0; j < N; ++j) {
        lo(j) = terms[0].q_min[j];
        hi(j) = terms[0].q_max[j];
      }
      for (int t = 1; t <= c.arm_order; ++t) {
        const Arms& a = terms[t - 1];
        if (a.n != N || a.term != t) return ConfigStatus::arms_missing;
        for (int j = 0; j < N; ++j) {
          if (a.q_min[j] != lo(j) || a.q_max[j] != hi(j)) return ConfigStatus::bad_message;
          for (int i = 0; i < N + 1; ++i) coef[static_cast<std::size_t>(t)](j, i) = a.c[j][i];
        }
      }
      typename PoseArms::Check check;
      arms = PoseArms::create(coef, lo, hi, &check);
      if (!arms) {
        detail = static_cast<std::uint8_t>(check.status);
        return ConfigStatus::map_refused;
      }
      const LimitsStatus ls = arms->check_limits({c.f_min, c.f_max});
      if (ls != LimitsStatus::ok) {
        detail = static_cast<std::uint8_t>(ls);
        return ConfigStatus::tda_refused;
      }
    }
    MapStatus ms = MapStatus::ok;
    const auto map = TendonMap<N, float>::create(r, &ms);
    if (!map) {
      detail = static_cast<std::uint8_t>(ms);
      return ConfigStatus::map_refused;
    }
    const auto tda = Tda::create(*map, {c.f_min, c.f_max});
    if (!tda) return ConfigStatus::tda_refused;
    ControllerConfigStatus cs = ControllerConfigStatus::ok;
    if (c.law == 0) {
      typename Joint::Config jc;
      if (!unpack(c, jc)) return ConfigStatus::bad_message;
      joint_ = Joint::create(*tda, jc, cs);
    } else if (c.law == 1) {
      typename Tendon::Config tc;
      if (!unpack(c, tc)) return ConfigStatus::bad_message;
      tendon_ = Tendon::create(*tda, tc, cs);
    } else {
      return ConfigStatus::bad_message;
    }
    if (!joint_ && !tendon_) {
      detail = static_cast<std::uint8_t>(cs);
      return ConfigStatus::controller_refused;
    }
    arms_ = arms;
    return ConfigStatus::ok;
  }

  std::optional<Joint> joint_;
  std::optional<Tendon> tendon_;
  std::optional<PoseArms> arms_;
};

}  // namespace tendon::pil
