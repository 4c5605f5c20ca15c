#pragma once
/// \file
/// The experiments library's one exception type.

#include <stdexcept>

namespace tendon::experiments {

/// Input the library cannot run: a malformed or refused finger file, map or
/// log, a setting out of its range, a file that cannot be written. what() is
/// one line that names the file and the key, or the setting, and the cause.
/// Nothing is written when a call throws it before its run starts.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace tendon::experiments
