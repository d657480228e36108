#include "asapp/common/file_util.h"

#include <filesystem>
#include <fstream>
#include <system_error>

#include "asapp/common/errors.h"

namespace asapp {

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  fs::path tmp = target;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InvalidInput(path + ": cannot open for writing");
    out << contents;
    out.flush();
    if (!out) throw InvalidInput(path + ": write failed");
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InvalidInput(path + ": cannot replace file: " + ec.message());
  }
}

void CreateDirectories(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InvalidInput(dir + ": cannot create directory: " + ec.message());
}

}  // namespace asapp
