#pragma once
/// \file
/// The description of a settings block, written once: a table of field
/// descriptors (name, unit, accessor, what create() requires) that the
/// check, the JSON writer and reader, the generated C++ of `tendon-sim tune
/// --emit-cpp` and the documentation test all walk. constexpr, no heap, no
/// RTTI: it compiles for the target. The controller's table is
/// ControllerConfig::fields() (controller_types.hpp); docs/api.md lists it.

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <tuple>
#include <type_traits>
#include <utility>

#include "tendon/detail/numeric.hpp"
#include "tendon/status.hpp"

namespace tendon {

/// What create() requires of a field's value (of every element of a vector).
enum class FieldRule {
  any,           ///< a choice (an enum): every value is accepted
  finite,        ///< finite, of either sign
  non_negative,  ///< finite and >= 0
  positive,      ///< finite and > 0
};

/// What a field holds; it follows from the member's type (shape_of).
enum class FieldShape {
  scalar,   ///< one Scalar
  joints,   ///< one Scalar per joint, an N-vector
  choice,   ///< an enum, written by its to_string() name
  tendons,  ///< one Scalar per tendon, an (N+1)-vector (shape_of<T, N>())
};

/// One field of a settings block.
struct FieldInfo {
  const char* block;  ///< the member of ControllerConfig that holds it ("gains", "safety", ...); "" at the top level
  const char* name;   ///< the member's name, also its JSON key and its name in docs/api.md
  const char* unit;   ///< SI unit as docs/api.md writes it; "" for a choice
  FieldRule rule;     ///< what create() requires
  /// What create() returns for a finite value that breaks the rule (a
  /// value that is not finite gives ControllerConfigStatus::not_finite).
  ControllerConfigStatus refusal;
};

/// A field descriptor: its FieldInfo and an accessor, get(config) -> a
/// reference to the member (const for a const config).
template <class Get>
struct Field {
  FieldInfo info;
  Get get;
};

/// Makes a Field; `get` is a captureless generic lambda, `[](auto& c) -> auto& { return c.safety.u_max; }`.
template <class Get>
constexpr Field<Get> field(const char* block, const char* name, const char* unit, FieldRule rule,
                           ControllerConfigStatus refusal, Get get) noexcept {
  return Field<Get>{FieldInfo{block, name, unit, rule, refusal}, get};
}

/// The shape of a member of type T.
template <class T>
constexpr FieldShape shape_of() noexcept {
  if constexpr (std::is_enum_v<T>) {
    return FieldShape::choice;
  } else if constexpr (std::is_arithmetic_v<T>) {
    return FieldShape::scalar;
  } else {
    static_assert(T::ColsAtCompileTime == 1 && T::RowsAtCompileTime > 0, "a field is a scalar, an enum or an N-vector");
    return FieldShape::joints;
  }
}

/// The shape of a member of type T in the configuration of an N-joint
/// finger: shape_of<T>(), with a vector of N + 1 told apart as per tendon.
template <class T, int N>
constexpr FieldShape shape_of() noexcept {
  if constexpr (!std::is_enum_v<T> && !std::is_arithmetic_v<T>) {
    if constexpr (T::RowsAtCompileTime == N + 1) return FieldShape::tendons;
  }
  return shape_of<T>();
}

/// The table of Config's fields as a constant (in read-only memory on the
/// target, not built at run time).
template <class Config>
inline constexpr auto kFields = Config::fields();

/// Calls visitor(const FieldInfo&, member) for every field of `config`
/// (const or not), in the order of the table Config::fields().
template <class Config, class Visitor>
constexpr void for_each_field(Config& config, Visitor&& visitor) {
  std::apply([&](const auto&... f) { (visitor(f.info, f.get(config)), ...); }, kFields<std::remove_const_t<Config>>);
}

/// Name of a rule (static storage, never null).
constexpr const char* to_string(FieldRule r) noexcept {
  switch (r) {
    case FieldRule::any: return "any";
    case FieldRule::finite: return "finite";
    case FieldRule::non_negative: return ">= 0";
    case FieldRule::positive: return "> 0";
  }
  return "unknown";
}

/// \copydoc to_string(FieldRule)
constexpr const char* to_string(FieldShape s) noexcept {
  switch (s) {
    case FieldShape::scalar: return "scalar";
    case FieldShape::joints: return "N-vector";
    case FieldShape::choice: return "choice";
    case FieldShape::tendons: return "(N+1)-vector";
  }
  return "unknown";
}

namespace detail {

// A value of any type, for counting an aggregate's members (never evaluated).
struct AnyMember {
  template <class T>
  constexpr operator T() const noexcept;  // NOLINT: implicit on purpose
};

template <class T, class Seq, class = void>
struct BraceInitializable : std::false_type {};
template <class T, std::size_t... I>
struct BraceInitializable<T, std::index_sequence<I...>, std::void_t<decltype(T{(void(I), AnyMember{})...})>>
    : std::true_type {};

/// The number of members of an aggregate T: the most initializers T{...}
/// takes. A member of aggregate type takes one initializer (AnyMember
/// converts to it), so nested blocks count once.
template <class T, std::size_t Count = 0>
constexpr std::size_t member_count() noexcept {
  static_assert(std::is_aggregate_v<T>, "member_count counts the members of an aggregate");
  if constexpr (Count > 64) {
    return Count;
  } else if constexpr (BraceInitializable<T, std::make_index_sequence<Count + 1>>::value) {
    return member_count<T, Count + 1>();
  } else {
    return Count;
  }
}

constexpr bool same_name(const char* a, const char* b) noexcept {
  while (*a != '\0' && *a == *b) {
    ++a;
    ++b;
  }
  return *a == *b;
}

/// The number of rows of a table whose block is `block`.
template <class Table>
constexpr std::size_t rows_in(const Table& table, const char* block) noexcept {
  return std::apply(
      [&](const auto&... f) { return (std::size_t(0) + ... + (same_name(f.info.block, block) ? 1u : 0u)); }, table);
}

// The precedence of a failing field's status: the refusals that say a
// law's loop would be off (k_p, k_pi) before all others, as the laws' own
// checks ran before the shared ones; within each group not_finite first,
// then the refusals in the order ControllerConfigStatus declares them.
constexpr int precedence(ControllerConfigStatus s, bool loop) noexcept {
  return (loop ? 0 : 16) + (s == ControllerConfigStatus::not_finite ? 0 : 1 + static_cast<int>(s));
}

constexpr bool names_a_loop(ControllerConfigStatus s) noexcept {
  return s == ControllerConfigStatus::kp_not_positive || s == ControllerConfigStatus::kp_internal_not_positive;
}

/// The check of one value after another: keeps the status first in
/// precedence. One out-of-line step per scalar keeps the check of a whole
/// table to a few instructions per field on the target.
template <class Scalar>
class FieldCheck {
 public:
  void value(const FieldInfo& f, Scalar v) noexcept {
    ControllerConfigStatus s = ControllerConfigStatus::ok;
    if (!std::isfinite(v)) {
      s = ControllerConfigStatus::not_finite;
    } else if ((f.rule == FieldRule::non_negative && !(v >= Scalar(0))) ||
               (f.rule == FieldRule::positive && !(v > Scalar(0)))) {
      s = f.refusal;
    }
    if (s == ControllerConfigStatus::ok) return;
    const int p = precedence(s, names_a_loop(f.refusal));
    if (p < best_) {
      best_ = p;
      result_ = s;
    }
  }
  ControllerConfigStatus result() const noexcept { return result_; }

 private:
  ControllerConfigStatus result_ = ControllerConfigStatus::ok;
  int best_ = 1 << 30;
};

/// The check of every field of `config` against its rule: of the fields
/// that fail, the status of the one first in precedence (above), or ok.
template <class Scalar, class Config>
ControllerConfigStatus check_fields(const Config& config) noexcept {
  FieldCheck<Scalar> check;
  for_each_field(config, [&](const FieldInfo& f, const auto& v) {
    using T = std::decay_t<decltype(v)>;
    if constexpr (std::is_arithmetic_v<T>) {
      check.value(f, v);
    } else if constexpr (!std::is_enum_v<T>) {
      for (Eigen::Index i = 0; i < v.size(); ++i) check.value(f, v(i));
    }
  });
  return check.result();
}

}  // namespace detail
}  // namespace tendon
