#pragma once
/// \file
/// The owner of a plant's other physics engine (host only, internal to
/// tendon::sim::Plant): a copy of the plant clones its engine.

#include <memory>
#include <utility>

#include "tendon/sim/plant_config.hpp"

namespace tendon::sim::detail {

/// A PlantEngine, or none, cloned when copied.
template <int N>
class EngineHandle {
 public:
  EngineHandle() = default;
  explicit EngineHandle(std::unique_ptr<PlantEngine<N>> engine) noexcept : engine_(std::move(engine)) {}
  EngineHandle(const EngineHandle& o) : engine_(o.engine_ ? o.engine_->clone() : nullptr) {}
  EngineHandle& operator=(const EngineHandle& o) {
    if (this != &o) engine_ = o.engine_ ? o.engine_->clone() : nullptr;
    return *this;
  }
  EngineHandle(EngineHandle&&) noexcept = default;
  EngineHandle& operator=(EngineHandle&&) noexcept = default;
  ~EngineHandle() = default;
  PlantEngine<N>* operator->() const noexcept { return engine_.get(); }
  explicit operator bool() const noexcept { return engine_ != nullptr; }

 private:
  std::unique_ptr<PlantEngine<N>> engine_;
};

}  // namespace tendon::sim::detail
