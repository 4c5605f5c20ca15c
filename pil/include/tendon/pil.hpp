#pragma once
/// \file
/// Umbrella header of the processor in the loop (docs/firmware.md,
/// "Processor in the loop"): the frames of a controller's serial link, the
/// messages, the controller built from the host's configuration, and the
/// target's side of the link with its watchdog. CMake target tendon::pil,
/// apart from the real-time core; like the core, no heap and no exceptions,
/// so a target's image can link it.

#include "tendon/pil/controller.hpp"
#include "tendon/pil/link.hpp"
#include "tendon/pil/protocol.hpp"
#include "tendon/pil/target.hpp"
