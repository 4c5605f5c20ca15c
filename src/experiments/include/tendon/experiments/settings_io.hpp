#pragma once
// A controller's settings as JSON and as C++, both from its table of fields
// (tendon::ControllerConfig::fields(), docs/api.md): JSON has one object per
// block keyed by the field names (dt at the top level), and the reader takes
// the same names; the C++ is one assignment per field, as `tune --emit-cpp`
// writes it.
#include <cstdio>
#include <set>
#include <string>
#include <type_traits>

#include <nlohmann/json.hpp>
#include <tendon/controller_types.hpp>

#include "tendon/experiments/common.hpp"

namespace tendon::experiments {

namespace settings_detail {

// "safety.u_max", or "dt" at the top level.
inline std::string path(const tendon::FieldInfo& f) {
  return *f.block != '\0' ? std::string(f.block) + "." + f.name : std::string(f.name);
}

inline nlohmann::json& slot(nlohmann::json& j, const tendon::FieldInfo& f) {
  return *f.block != '\0' ? j[f.block][f.name] : j[f.name];
}

inline const nlohmann::json* find(const nlohmann::json& j, const tendon::FieldInfo& f) {
  const nlohmann::json* block = &j;
  if (*f.block != '\0') {
    const auto b = j.find(f.block);
    if (b == j.end()) return nullptr;
    block = &*b;
  }
  const auto v = block->find(f.name);
  return v == block->end() ? nullptr : &*v;
}

// The shortest decimal that reads back as the same double.
inline std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace settings_detail

/// Every field of `config` (ControllerConfig) as JSON, with a "units" object
/// of the same shape.
template <class Config>
nlohmann::json settings_json(const Config& config) {
  nlohmann::json j = nlohmann::json::object();
  nlohmann::json units = nlohmann::json::object();
  tendon::for_each_field(config, [&](const tendon::FieldInfo& f, const auto& v) {
    using T = std::decay_t<decltype(v)>;
    nlohmann::json& out = settings_detail::slot(j, f);
    if constexpr (std::is_enum_v<T>) {
      out = tendon::to_string(v);
    } else if constexpr (std::is_arithmetic_v<T>) {
      out = static_cast<double>(v);
    } else {
      out = nlohmann::json::array();
      for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(static_cast<double>(v(i)));
    }
    if (*f.unit != '\0') settings_detail::slot(units, f) = f.unit;
  });
  j["units"] = units;
  return j;
}

/// Reads into `config` the fields `j` gives (settings_json's shape; a field
/// left out keeps its value, "units" is ignored). Throws Error naming
/// `where` and the field for a key that is no field, a value of the wrong
/// type, or a vector of the wrong length. It does not check the values:
/// create() does.
template <class Config>
void read_settings(const nlohmann::json& j, Config& config, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": the settings must be an object");
  std::set<std::string> known;
  tendon::for_each_field(config,
                         [&](const tendon::FieldInfo& f, const auto&) { known.insert(settings_detail::path(f)); });
  for (const auto& [key, value] : j.items()) {
    if (key == "units") continue;
    if (value.is_object()) {
      for (const auto& item : value.items())
        if (!known.count(key + "." + item.key())) throw Error(where + ": no setting " + key + "." + item.key());
    } else if (!known.count(key)) {
      throw Error(where + ": no setting " + key);
    }
  }
  tendon::for_each_field(config, [&](const tendon::FieldInfo& f, auto& v) {
    using T = std::decay_t<decltype(v)>;
    const nlohmann::json* given = settings_detail::find(j, f);
    if (given == nullptr) return;
    const std::string name = where + ": " + settings_detail::path(f);
    if constexpr (std::is_enum_v<T>) {
      if (!given->is_string() || !tendon::from_string(given->template get<std::string>().c_str(), v))
        throw Error(name + ": not one of its choices");
    } else if constexpr (std::is_arithmetic_v<T>) {
      if (!given->is_number()) throw Error(name + ": not a number");
      v = static_cast<T>(given->template get<double>());
    } else {
      const std::string want = std::to_string(v.size()) + " numbers (one per " +
                               (v.size() == config.stiffness.k.size() + 1 ? "tendon" : "joint") + ")";
      if (!given->is_array() || given->size() != static_cast<std::size_t>(v.size()))
        throw Error(name + ": not " + want);
      for (Eigen::Index i = 0; i < v.size(); ++i) {
        const nlohmann::json& e = (*given)[static_cast<std::size_t>(i)];
        if (!e.is_number()) throw Error(name + ": not " + want);
        v(i) = static_cast<typename T::Scalar>(e.template get<double>());
      }
    }
  });
}

/// Every field of `config` as C++ statements on a configuration named
/// `var` of scalar type `scalar`, one per line, each after `indent`, with
/// its unit: `c.safety.u_max = S(24);  // [V]`.
template <class Config>
std::string settings_cpp(const Config& config, const std::string& var, const std::string& scalar,
                         const std::string& indent) {
  std::string out;
  tendon::for_each_field(config, [&](const tendon::FieldInfo& f, const auto& v) {
    using T = std::decay_t<decltype(v)>;
    out += indent + var + "." + settings_detail::path(f);
    if constexpr (std::is_enum_v<T>) {
      static_assert(std::is_same_v<T, tendon::Saturation>, "settings_cpp spells no other choice yet");
      out += std::string(" = tendon::Saturation::") + tendon::to_string(v) + ";";
    } else if constexpr (std::is_arithmetic_v<T>) {
      out += " = " + scalar + "(" + settings_detail::number(static_cast<double>(v)) + ");";
    } else {
      out += " << ";
      for (Eigen::Index i = 0; i < v.size(); ++i)
        out += (i ? ", " : "") + scalar + "(" + settings_detail::number(static_cast<double>(v(i))) + ")";
      out += ";";
    }
    if (*f.unit != '\0') out += std::string("  // [") + f.unit + "]";
    out += "\n";
  });
  return out;
}

}  // namespace tendon::experiments
