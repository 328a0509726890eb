// Error types thrown by aeroscan's library code. The command line prints the
// message as one line and exits 2 for BadInput, 1 for everything else.
#pragma once

#include <stdexcept>
#include <string>

namespace aeroscan {

// Base of every error aeroscan throws on purpose.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// The caller gave something unusable: a missing file, a NaN in a mesh, an
// option out of range. The message names the file or field and the fix.
class BadInputError : public Error {
 public:
  explicit BadInputError(const std::string& message) : Error(message) {}
};

// Reading or writing a file failed for a reason outside the input's content.
class IoError : public Error {
 public:
  explicit IoError(const std::string& message) : Error(message) {}
};

// An external program (COLMAP, ...) failed or returned something unusable.
class ExternalToolError : public Error {
 public:
  explicit ExternalToolError(const std::string& message) : Error(message) {}
};

}  // namespace aeroscan
