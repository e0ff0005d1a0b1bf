// Two kinds of failure, mapped to the command's exit codes: bad input (2) and run time (1).
#pragma once

#include <stdexcept>
#include <string>

namespace armsim {

// A file, field or value supplied by the user is wrong. The message names the file and the field.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A file a controller needs that is not made yet (its networks, before `armsim train`): it blocks
// that controller alone; checking a scene warns with the command that makes it.
struct MissingWeightsError : InputError {
  using InputError::InputError;
};

// Refuses a path with a NUL character (the C file functions would silently cut it) or an empty
// one; `what` names the field the path came from.
void check_path_text(const std::string& path, const std::string& what);

}  // namespace armsim
