#pragma once
/// \file
/// What each image supplies to main.cpp, which owns SysTick and the
/// start-up: the construction of its controllers and one control tick of
/// all its fingers (with finger_tick.hpp). fw_control.cpp, fw_finger.cpp
/// and fw_hand.cpp are three such images.

#include <cstdint>

namespace fw::image {

/// The control rate [Hz]: SysTick's; the controllers' dt is its inverse.
inline constexpr std::uint32_t kRateHz = 1000;

/// Builds the image's controllers from its constants. \return false if a
/// configuration was refused: the image then never starts SysTick, so the
/// motors are never driven
bool init() noexcept;

/// One control tick of every finger, from the SysTick interrupt. \return
/// false if a finger's tick was a fault (a failed or implausible reading:
/// that controller held)
bool tick() noexcept;

}  // namespace fw::image
