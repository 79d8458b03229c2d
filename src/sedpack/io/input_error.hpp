// Error type for malformed user-supplied input files (particles.csv and friends). The message
// always starts "FILE:LINE: " and names the offending column, so a user editing a file by hand
// can go straight to the bad field.
#pragma once

#include <stdexcept>

namespace sedpack {

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace sedpack
