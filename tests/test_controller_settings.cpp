// The controller's table of settings (ControllerConfig::fields()) and what
// is driven from it: the checks of create(), the JSON writer and reader and
// the C++ of `tune --emit-cpp` (src/settings_io.hpp), docs/api.md's settings
// table; and the setup calls of 2.0 (create from a map or R, the status
// overloads, preload_tensions).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include <tendon/tendon.hpp>

#include "alloc_probe.hpp"
#include "valid_config.hpp"
#include <tendon/experiments/settings_io.hpp>

namespace {

using tendon::ControllerConfigStatus;
using tendon::FieldInfo;
using tendon::FieldRule;
using tendon::FieldShape;

using tendon_test::valid_config;

std::string path(const FieldInfo& f) { return *f.block ? std::string(f.block) + "." + f.name : std::string(f.name); }

// What docs/api.md says create() requires of a field.
std::string requirement(const FieldInfo& f) {
  if (f.rule == FieldRule::any) return "any";
  return std::string(tendon::to_string(f.rule)) + ", else `" + tendon::to_string(f.refusal) + "`";
}

std::string shape_name(FieldShape s) {
  return s == FieldShape::choice ? "choice: `scale`, `clamp`" : tendon::to_string(s);
}

struct Row {
  std::string field, law, unit, shape, rule;
  bool operator<(const Row& o) const {
    return std::tie(field, law, unit, shape, rule) < std::tie(o.field, o.law, o.unit, o.shape, o.rule);
  }
};

template <class C>
std::vector<Row> rows(const std::string& law) {
  std::vector<Row> out;
  const typename C::Config c{};
  tendon::for_each_field(c, [&](const FieldInfo& f, const auto& v) {
    using T = std::decay_t<decltype(v)>;
    out.push_back({path(f), law, f.unit, shape_name(tendon::shape_of<T, C::kJoints>()), requirement(f)});
  });
  return out;
}

// Sets field number `index` of the table (for_each_field's order) to `value`
// (one element of a vector: `element`); false if it is a choice.
template <class Config, class S>
bool set_field(Config& c, int index, S value, Eigen::Index element = 0) {
  int k = 0;
  bool set = false;
  tendon::for_each_field(c, [&](const FieldInfo&, auto& v) {
    using T = std::decay_t<decltype(v)>;
    if (k++ != index) return;
    if constexpr (std::is_arithmetic_v<T>) {
      v = value;
      set = true;
    } else if constexpr (!std::is_enum_v<T>) {
      v(element) = value;
      set = true;
    }
  });
  return set;
}

template <class C>
void every_field_refuses_with_its_status() {
  using S = typename C::Scalar;
  const typename C::Config good = valid_config<C>();
  ASSERT_EQ(C::check(good), ControllerConfigStatus::ok);
  std::vector<FieldInfo> infos;
  tendon::for_each_field(good, [&](const FieldInfo& f, const auto&) { infos.push_back(f); });
  for (int i = 0; i < static_cast<int>(infos.size()); ++i) {
    const FieldInfo& f = infos[static_cast<std::size_t>(i)];
    SCOPED_TRACE(path(f));
    for (S bad : {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                  -std::numeric_limits<S>::infinity()}) {
      typename C::Config c = good;
      if (!set_field(c, i, bad, C::kJoints - 1)) break;  // a choice
      EXPECT_EQ(C::check(c), ControllerConfigStatus::not_finite);
    }
    typename C::Config c = good;
    if (f.rule == FieldRule::any) {
      EXPECT_FALSE(set_field(c, i, S(0)));
      continue;
    }
    ASSERT_NE(f.refusal, ControllerConfigStatus::ok);
    ASSERT_TRUE(set_field(c, i, S(-1)));
    EXPECT_EQ(C::check(c), f.rule == FieldRule::finite ? ControllerConfigStatus::ok : f.refusal);
    c = good;
    set_field(c, i, S(0));
    EXPECT_EQ(C::check(c), f.rule == FieldRule::positive ? f.refusal : ControllerConfigStatus::ok);
    c = good;
    set_field(c, i, S(1e-3));
    EXPECT_EQ(C::check(c), ControllerConfigStatus::ok);
  }
}

TEST(ControllerSettings, EveryFieldOfTheTableRefusesABadValueWithItsStatus) {
  every_field_refuses_with_its_status<tendon::JointSpaceController<3, double>>();
  every_field_refuses_with_its_status<tendon::TendonSpaceController<3, double>>();
  every_field_refuses_with_its_status<tendon::JointSpaceController<2, float>>();
  every_field_refuses_with_its_status<tendon::TendonSpaceController<4, float>>();
}

TEST(ControllerSettings, ALawsLoopGainIsNamedBeforeANonFiniteSharedSettingAsIn1x) {
  using C = tendon::JointSpaceController3d;
  auto c = valid_config<C>();
  c.gains.kp(0) = 0.0;
  c.gains.kd = std::nan("");
  EXPECT_EQ(C::check(c), ControllerConfigStatus::kp_not_positive);
  c = valid_config<C>();
  c.gains.kp(0) = 0.0;
  c.gains.kp_internal = std::nan("");
  EXPECT_EQ(C::check(c), ControllerConfigStatus::not_finite);
  c = valid_config<C>();
  c.safety.lock_gain = -1.0;
  c.dt = std::nan("");
  EXPECT_EQ(C::check(c), ControllerConfigStatus::not_finite);
  c = valid_config<C>();
  c.safety.u_max = 0.0;
  c.dt = 0.0;
  EXPECT_EQ(C::check(c), ControllerConfigStatus::bad_voltage_limit);
}

TEST(ControllerSettings, NamesAreUniqueAndEveryNumberHasAUnit) {
  for (const auto& table : {rows<tendon::JointSpaceController3d>("j"), rows<tendon::TendonSpaceController3d>("t")}) {
    std::set<std::string> seen;
    for (const Row& r : table) {
      EXPECT_TRUE(seen.insert(r.field).second) << r.field;
      EXPECT_EQ(r.unit.empty(), r.shape.rfind("choice", 0) == 0) << r.field;
    }
  }
  EXPECT_EQ(rows<tendon::JointSpaceController3d>("j").size(), 27u);
  EXPECT_EQ(rows<tendon::TendonSpaceController3d>("t").size(), 26u);
}

// A Gains with a member its table leaves out.
struct GainsWithAnUnlistedMember {
  double kp = 0, kd = 0, kff = 0;
  static constexpr auto fields() noexcept { return tendon::TendonSpaceGains<double>::fields(); }
};

TEST(ControllerSettings, AMemberMissingFromTheTableIsCaughtByTheCount) {
  using tendon::detail::member_count;
  using tendon::detail::table_complete;
  static_assert(member_count<tendon::StiffnessSettings<3, double>>() == 4);
  static_assert(member_count<tendon::SafetySettings<float>>() == 10);
  static_assert(member_count<tendon::JointSpaceGains<3, float>>() == 3);
  static_assert(member_count<tendon::ControllerConfig<tendon::TendonSpaceGains<>, 3>>() == 7);
  static_assert(member_count<tendon::SheathSettings<3, double>>() == 3);
  static_assert(member_count<tendon::TensionLoopSettings<double>>() == 3);
  static_assert(member_count<GainsWithAnUnlistedMember>() == 3);
  static_assert(table_complete<tendon::JointSpaceGains<3, double>, 3, double>());
  static_assert(table_complete<tendon::TendonSpaceGains<float>, 5, float>());
  // Controller<Law> static_asserts this; the law would not compile.
  static_assert(!table_complete<GainsWithAnUnlistedMember, 3, double>());
  SUCCEED();
}

// docs/api.md's settings table: the rows after the marker, up to the first
// line that is not a table row.
std::vector<Row> documented_rows() {
  std::ifstream in(std::string(TENDON_SOURCE_DIR) + "/docs/api.md");
  EXPECT_TRUE(in.good()) << "docs/api.md not found";
  std::vector<Row> out;
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.find("<!-- settings table") != std::string::npos) {
      inside = true;
      continue;
    }
    if (!inside) continue;
    if (line.rfind("|", 0) != 0) {
      if (!out.empty()) break;
      continue;
    }
    if (line.rfind("| field", 0) == 0 || line.rfind("|---", 0) == 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    std::string cell;
    while (std::getline(ss, cell, '|')) {
      const auto a = cell.find_first_not_of(' ');
      const auto b = cell.find_last_not_of(' ');
      cells.push_back(a == std::string::npos ? std::string() : cell.substr(a, b - a + 1));
    }
    EXPECT_EQ(cells.size(), 5u) << line;
    if (cells.size() != 5u) continue;
    if (cells[0].size() > 2 && cells[0].front() == '`' && cells[0].back() == '`')
      cells[0] = cells[0].substr(1, cells[0].size() - 2);
    out.push_back({cells[0], cells[1], cells[2], cells[3], cells[4]});
  }
  return out;
}

TEST(ControllerSettings, DocsListEveryFieldOfTheTableAndNoOther) {
  // A field the same in both laws is one row, "both".
  std::set<Row> want;
  const std::vector<Row> joint = rows<tendon::JointSpaceController3d>("joint space");
  const std::vector<Row> tendon_rows = rows<tendon::TendonSpaceController3d>("tendon space");
  auto in = [](const std::vector<Row>& v, Row r, const std::string& law) {
    r.law = law;
    for (const Row& x : v)
      if (!(x < r) && !(r < x)) return true;
    return false;
  };
  for (Row r : joint) {
    if (in(tendon_rows, r, "tendon space")) r.law = "both";
    want.insert(r);
  }
  for (Row r : tendon_rows)
    if (!in(joint, r, "joint space")) want.insert(r);
  const std::vector<Row> doc = documented_rows();
  const std::set<Row> have(doc.begin(), doc.end());
  EXPECT_EQ(have.size(), doc.size()) << "a row of docs/api.md's settings table is there twice";
  for (const Row& r : want)
    EXPECT_TRUE(have.count(r)) << "docs/api.md's settings table lacks: | `" << r.field << "` | " << r.law << " | "
                               << r.unit << " | " << r.shape << " | " << r.rule << " |";
  for (const Row& r : have)
    EXPECT_TRUE(want.count(r)) << "docs/api.md's settings table has a row no table field matches: | `" << r.field
                               << "` | " << r.law << " | " << r.unit << " | " << r.shape << " | " << r.rule << " |";
}

template <class C>
typename C::Config unusual_config() {
  using S = typename C::Scalar;
  typename C::Config c = valid_config<C>();
  int k = 0;
  tendon::for_each_field(c, [&](const FieldInfo&, auto& v) {
    using T = std::decay_t<decltype(v)>;
    ++k;
    if constexpr (std::is_enum_v<T>) {
      v = tendon::Saturation::clamp;
    } else if constexpr (std::is_arithmetic_v<T>) {
      v = S(0.125) * S(k);
    } else {
      for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = S(0.5) * S(k) + S(i);
    }
  });
  return c;
}

template <class C>
void json_round_trip() {
  const typename C::Config written = unusual_config<C>();
  const nlohmann::json j = tendon::experiments::settings_json(written);
  typename C::Config read{};
  tendon::experiments::read_settings(j, read, "test");
  EXPECT_EQ(tendon::experiments::settings_json(read).dump(), j.dump());
  int differ = 0;
  tendon::for_each_field(written, [&](const FieldInfo& f, const auto& v) {
    tendon::for_each_field(read, [&](const FieldInfo& g, const auto& w) {
      if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::decay_t<decltype(w)>>) {
        if (std::string(f.name) == g.name && std::string(f.block) == g.block && !(v == w)) ++differ;
      }
    });
  });
  EXPECT_EQ(differ, 0);
}

TEST(ControllerSettings, JsonWritesEveryFieldByItsNameAndReadsItBack) {
  json_round_trip<tendon::JointSpaceController3d>();
  json_round_trip<tendon::TendonSpaceController<2, double>>();
  json_round_trip<tendon::JointSpaceController3f>();
  const nlohmann::json j = tendon::experiments::settings_json(valid_config<tendon::JointSpaceController3d>());
  EXPECT_EQ(j["safety"]["u_max"], 24.0);
  EXPECT_EQ(j["safety"]["saturation"], "scale");
  EXPECT_EQ(j["gains"]["kp"].size(), 3u);
  EXPECT_EQ(j["dt"], 0.001);
  EXPECT_EQ(j["units"]["floor"]["stall_voltage"], "V/N");
  EXPECT_EQ(j["units"]["tension"]["feedforward"], "V/N");
  EXPECT_EQ(j["sheath"]["friction"].size(), 4u);  // one per tendon
  EXPECT_EQ(j.size(), 8u);                        // gains, stiffness, safety, floor, tension, sheath, dt, units
}

TEST(ControllerSettings, JsonReaderRefusesAnUnknownKeyAWrongLengthOrAnUnknownChoice) {
  using C = tendon::JointSpaceController3d;
  auto c = valid_config<C>();
  EXPECT_THROW(tendon::experiments::read_settings(nlohmann::json{{"safety", {{"u_maxx", 1}}}}, c, "t"),
               tendon::experiments::Error);
  EXPECT_THROW(tendon::experiments::read_settings(nlohmann::json{{"period", 1}}, c, "t"), tendon::experiments::Error);
  EXPECT_THROW(tendon::experiments::read_settings(nlohmann::json{{"gains", {{"kp", {1, 2}}}}}, c, "t"),
               tendon::experiments::Error);
  EXPECT_THROW(tendon::experiments::read_settings(nlohmann::json{{"safety", {{"saturation", "cut"}}}}, c, "t"),
               tendon::experiments::Error);
  EXPECT_THROW(tendon::experiments::read_settings(nlohmann::json{{"dt", "fast"}}, c, "t"), tendon::experiments::Error);
  tendon::experiments::read_settings(nlohmann::json{{"dt", 0.002}, {"safety", {{"saturation", "clamp"}}}}, c, "t");
  EXPECT_EQ(c.dt, 0.002);
  EXPECT_EQ(c.safety.saturation, tendon::Saturation::clamp);
  EXPECT_EQ(c.safety.u_max, 24.0);  // left out: kept
}

TEST(ControllerSettings, EmittedCppSetsEveryFieldOfTheTableOnce) {
  using C = tendon::JointSpaceController3d;
  const std::string cpp = tendon::experiments::settings_cpp(valid_config<C>(), "c", "S", "  ");
  std::vector<std::string> lines;
  std::stringstream ss(cpp);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  const std::vector<Row> table = rows<C>("");
  ASSERT_EQ(lines.size(), table.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    const std::string lhs =
        "  c." + table[i].field + (table[i].shape.find("vector") != std::string::npos ? " << " : " = ");
    EXPECT_EQ(lines[i].rfind(lhs, 0), 0u) << lines[i];
  }
  EXPECT_NE(cpp.find("  c.safety.u_max = S(24);  // [V]\n"), std::string::npos) << cpp;
  EXPECT_NE(cpp.find("  c.safety.saturation = tendon::Saturation::scale;\n"), std::string::npos) << cpp;
  EXPECT_NE(cpp.find("  c.stiffness.k << S(0.20000000000000001), S(0.20000000000000001), S(0.20000000000000001);"),
            std::string::npos)
      << cpp;
}

// --- Setup calls --------------------------------------------------------------

using Js = tendon::JointSpaceController3d;
using Tda = tendon::TensionDistribution3d;

TEST(ControllerSetup, CreateFromRBuildsTheSameControllerAsFromItsTda) {
  const auto config = valid_config<Js>();
  tendon::SetupStatus st;
  const auto from_r = Js::create(tendon::presets::r2_index_radii(), {8.9, 178.0}, config, st);
  ASSERT_TRUE(from_r.has_value());
  EXPECT_TRUE(st.ok());
  EXPECT_STREQ(tendon::to_string(st), "ok");
  const auto from_map = Js::create(*tendon::presets::r2_index<double>(), {8.9, 178.0}, config);
  const auto from_tda = Js::create(*Tda::create(*tendon::presets::r2_index<double>(), {8.9, 178.0}), config);
  ASSERT_TRUE(from_map && from_tda);
  EXPECT_EQ(from_r->tda().limits().f_min, 8.9);
  EXPECT_EQ(from_r->tda().limits().f_max, 178.0);
  EXPECT_EQ(from_r->tda().map().R(), from_tda->tda().map().R());
  // The same tick from each.
  Js a = *from_r, b = *from_map, c = *from_tda;
  Js::Input in;
  in.tension = a.preload_tensions();
  in.joint_angle << 0.1, -0.2, 0.3;
  Js::Reference ref;
  Js::Output oa, ob, oc;
  EXPECT_EQ(a.update(in, ref, oa), b.update(in, ref, ob));
  EXPECT_EQ(oa.u, ob.u);
  EXPECT_EQ(c.update(in, ref, oc), tendon::ControlStatus::ok);
  EXPECT_EQ(oa.u, oc.u);
}

TEST(ControllerSetup, CreateFromRNamesTheStageThatRefused) {
  const auto config = valid_config<Js>();
  tendon::SetupStatus st;
  auto bad_r = tendon::presets::r2_index_radii();
  bad_r(0, 0) = std::nan("");
  EXPECT_FALSE(Js::create(bad_r, {8.9, 178.0}, config, st).has_value());
  EXPECT_EQ(st.map, tendon::MapStatus::not_finite);
  EXPECT_STREQ(tendon::to_string(st), "not_finite");
  EXPECT_FALSE(Js::create(tendon::presets::r2_index_radii(), {8.9, 9.0}, config, st).has_value());
  EXPECT_EQ(st.map, tendon::MapStatus::ok);
  EXPECT_EQ(st.limits, tendon::LimitsStatus::breaks_condition_15);
  EXPECT_EQ(st.config, ControllerConfigStatus::ok);  // not reached
  auto off = config;
  off.gains.kp_internal = 0.0;
  EXPECT_FALSE(Js::create(*tendon::presets::r2_index<double>(), {8.9, 178.0}, off, st).has_value());
  EXPECT_EQ(st.limits, tendon::LimitsStatus::ok);
  EXPECT_EQ(st.config, ControllerConfigStatus::kp_internal_not_positive);
  EXPECT_FALSE(st.ok());
  EXPECT_FALSE(Js::create(tendon::presets::r2_index_radii(), {8.9, 178.0}, off).has_value());
}

TEST(ControllerSetup, TheStatusOverloadsAgreeAndThe1xPointerFormStillWorks) {
  const Tda tda = *Tda::create(*tendon::presets::r2_index<double>(), {8.9, 178.0});
  auto off = valid_config<Js>();
  off.gains.kp(1) = -1.0;
  ControllerConfigStatus by_ref = ControllerConfigStatus::ok;
  EXPECT_FALSE(Js::create(tda, off, by_ref).has_value());
  EXPECT_EQ(by_ref, ControllerConfigStatus::kp_not_positive);
  ControllerConfigStatus by_pointer = ControllerConfigStatus::ok;
  EXPECT_FALSE(Js::create(tda, off, &by_pointer).has_value());
  EXPECT_EQ(by_pointer, ControllerConfigStatus::kp_not_positive);
  EXPECT_FALSE(Js::create(tda, off, nullptr).has_value());
  EXPECT_TRUE(Js::create(tda, valid_config<Js>(), &by_pointer).has_value());
  EXPECT_EQ(by_pointer, ControllerConfigStatus::ok);
}

// The first tick at rest on the preload asks for the preload itself.
template <class C>
void preload_is_what_the_first_tick_at_rest_asks_for(bool floor) {
  using S = typename C::Scalar;
  auto config = valid_config<C>();
  if (floor) {
    config.floor.motor_dc_gain = S(3.1e-3);
    config.floor.stall_voltage = S(6e-3);
    config.floor.offset = S(0.6);
  }
  const auto c = C::create(tendon::presets::r2_index_radii<S>(), {S(8.9), S(178)}, config);
  ASSERT_TRUE(c.has_value());
  tendon_test::AllocationProbe probe;
  const auto f = c->preload_tensions();
  EXPECT_EQ(probe.allocations(), 0u);
  typename C::Tda::Result zero;
  ASSERT_EQ(c->tda().solve(Eigen::Matrix<S, 3, 1>::Zero(), zero), tendon::SolveStatus::ok);
  // Without the floor, the TDA's zero-torque tensions; with it, raised along w.
  const S tol = std::is_same_v<S, float> ? S(1e-4) : S(1e-10);
  if (!floor) {
    EXPECT_LE((f - zero.f).cwiseAbs().maxCoeff(), tol * S(178));
  } else {
    const auto rise = (f - zero.f).eval();
    EXPECT_GE(rise.minCoeff(), -tol * S(178));
    const auto w = c->tda().map().w();
    EXPECT_LE((rise - w * (rise.dot(w) / w.squaredNorm())).cwiseAbs().maxCoeff(), tol * S(178));
  }
  auto copy = *c;
  typename C::Input in;
  in.tension = f;
  typename C::Reference ref;
  typename C::Output out;
  EXPECT_EQ(copy.update(in, ref, out), tendon::ControlStatus::ok);
  EXPECT_LE((out.f_d - f).cwiseAbs().maxCoeff(), tol * S(178));
}

TEST(ControllerSetup, PreloadTensionsAreWhatTheFirstTickAtRestAsksFor) {
  for (bool floor : {false, true}) {
    SCOPED_TRACE(floor ? "floor on" : "floor off");
    preload_is_what_the_first_tick_at_rest_asks_for<tendon::JointSpaceController3d>(floor);
    preload_is_what_the_first_tick_at_rest_asks_for<tendon::TendonSpaceController3d>(floor);
    preload_is_what_the_first_tick_at_rest_asks_for<tendon::JointSpaceController3f>(floor);
  }
}

}  // namespace
