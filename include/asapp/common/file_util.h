/// \file
/// Small file helpers shared by the writers: atomic replacement and directory creation.
#ifndef ASAPP_COMMON_FILE_UTIL_H_
#define ASAPP_COMMON_FILE_UTIL_H_

#include <string>

namespace asapp {

/// Writes `contents` to `path` through a temporary file in the same directory, then renames it
/// into place, so a reader never sees a half-written file. Throws InvalidInput on failure.
void WriteFileAtomically(const std::string& path, const std::string& contents);

/// Creates `dir` and its parents if needed. Throws InvalidInput when that fails.
void CreateDirectories(const std::string& dir);

}  // namespace asapp

#endif  // ASAPP_COMMON_FILE_UTIL_H_
