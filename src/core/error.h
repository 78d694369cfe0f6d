// The exception hierarchy of ivorybill. Library code throws these and never exits; src/cli catches
// them, prints one message and maps the class to an exit code (ConfigError -> 2, the rest -> 1).
// A message names the file, the field, the value and the limit, so the user can fix the input.
#pragma once

#include <stdexcept>
#include <string>

namespace ivorybill {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A usage or configuration mistake: bad YAML, unknown key, bad --set, wrong command-line flag.
class ConfigError : public Error {
 public:
  using Error::Error;
};

// The data in a file is malformed or inconsistent (truncated, wrong magic, NaN voxels, ...).
class InvalidInputError : public Error {
 public:
  using Error::Error;
};

// The file system refused: missing file, no permission, disk full, locked run directory.
class IOError : public Error {
 public:
  using Error::Error;
};

// The work needs more memory (or other resource) than the machine has.
class ResourceError : public Error {
 public:
  using Error::Error;
};

// A numerical solver failed or a fit is not identifiable.
class SolverError : public Error {
 public:
  using Error::Error;
};

// The user (or a progress callback) asked to stop.
class CancelledError : public Error {
 public:
  using Error::Error;
};

}  // namespace ivorybill
