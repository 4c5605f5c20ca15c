#pragma once
// Finger files (JSON with comments): reading them with one-line errors that
// name the file and the key path, the built-in R2 index finger, and the
// commented template that `tendon-sim finger --template N` writes.

#include <string>

#include "tendon/experiments/finger.hpp"

namespace tendon::experiments {

/// The built-in finger, fingers/r2-index.json as compiled into the program.
const FingerSpec& builtin_finger();

/// Reads a finger from JSON text. Keys the text leaves out take the value of
/// `defaults` (for another N than the defaults', each joint takes the
/// defaults' proximal joint and each tendon their first tendon). Throws
/// Error "<source>: <key path>: <what is wrong>" for a malformed file,
/// and the library's reason for a refused map or limits.
FingerSpec parse_finger(const std::string& text, const std::string& source, const FingerSpec* defaults);

/// "r2-index" (the built-in finger) or the path of a finger file.
FingerSpec load_finger(const std::string& name_or_path);

/// True if the --finger value names a file rather than a preset.
bool is_finger_file(const std::string& name_or_path);

/// A commented finger file for n joints (1..kMaxJoints) that runs as it is;
/// with pose_dependent, its moment arms change with the pose (polynomial
/// entries, docs/your-finger.md section 7).
std::string finger_template(int n, bool pose_dependent = false);

/// One line: which keys took the R2 defaults (empty if none did).
std::string describe_defaults(const FingerSpec& f);

/// The map of a preset or a finger file (`finger`), or of a CSV map file
/// (`csv_file`, when not empty), as the map, tda and tda-grid commands take it.
MapSource load_map_option(const std::string& finger, const std::string& csv_file);

}  // namespace tendon::experiments
