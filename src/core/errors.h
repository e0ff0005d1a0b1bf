// Two kinds of failure, mapped to the command's exit codes: bad input (2) and run time (1).
#pragma once

#include <stdexcept>
#include <string>

namespace armsim {

// A file, field or value supplied by the user is wrong. The message names the file and the field.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Networks a controller needs that are not made yet (before `armsim train`) or not made for it
// (another sample time or arm file): they block that controller alone; checking a scene warns
// with the command that makes fitting ones.
struct UnfitWeightsError : InputError {
  using InputError::InputError;
};

// Refuses a path with a NUL character (the C file functions would silently cut it) or an empty
// one; `what` names the field the path came from.
void check_path_text(const std::string& path, const std::string& what);

}  // namespace armsim
