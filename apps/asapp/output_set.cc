#include "output_set.h"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <system_error>

#include "asapp/common/errors.h"
#include "asapp/common/file_util.h"

namespace asapp::cli {
namespace {

namespace fs = std::filesystem;

bool IsPlainName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos;
}

void WriteWhole(const fs::path& path, const std::string& contents) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InvalidInput(path.string() + ": cannot open for writing");
  out << contents;
  out.flush();
  if (!out) throw InvalidInput(path.string() + ": write failed");
}

void Rename(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) throw InvalidInput(to.string() + ": cannot replace file: " + ec.message());
}

/// The files the summary at `path` lists (none when it is missing or unreadable).
std::vector<std::string> ListedFiles(const fs::path& path) {
  std::vector<std::string> names;
  std::ifstream in(path);
  if (!in) return names;
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("files") || !j["files"].is_object()) return names;
  for (const auto& [name, entry] : j["files"].items()) names.push_back(name);
  return names;
}

}  // namespace

std::string NewRunId() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof(stamp), "%Y%m%dT%H%M%SZ", &utc);
  std::random_device device;
  char id[64];
  std::snprintf(id, sizeof(id), "%s-%08x", stamp, static_cast<unsigned>(device()));
  return id;
}

std::string Fnv1a64Hex(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

OutputSet::OutputSet(std::string dir, std::string summary_name)
    : dir_(std::move(dir)), summary_name_(std::move(summary_name)), run_id_(NewRunId()) {}

void OutputSet::Add(const std::string& name, std::string contents) {
  if (!IsPlainName(name) || name == summary_name_) throw InvalidInput("output set: bad file name '" + name + "'");
  files_.emplace_back(name, std::move(contents));
}

void OutputSet::Commit(nlohmann::json* summary) {
  CreateDirectories(dir_);
  const fs::path dir(dir_);
  const fs::path staging = dir / (".asapp-staging-" + run_id_);
  CreateDirectories(staging.string());
  nlohmann::json listing = nlohmann::json::object();
  for (const auto& [name, contents] : files_) {
    WriteWhole(staging / name, contents);
    listing[name] = {{"bytes", contents.size()}, {"fnv1a64", Fnv1a64Hex(contents)}};
  }
  (*summary)["run_id"] = run_id_;
  (*summary)["files"] = listing;
  WriteWhole(staging / summary_name_, summary->dump(2) + "\n");

  // From here to the last rename DIR holds no summary: no set is committed.
  const std::vector<std::string> previous = ListedFiles(dir / summary_name_);
  std::error_code ec;
  fs::remove(dir / summary_name_, ec);
  if (ec) throw InvalidInput((dir / summary_name_).string() + ": cannot remove the previous summary: " + ec.message());
  for (const auto& [name, contents] : files_) Rename(staging / name, dir / name);
  Rename(staging / summary_name_, dir / summary_name_);
  fs::remove(staging, ec);

  // Companions of the previous run that this one did not write (fewer robots, no outliers.csv).
  std::set<std::string> current{summary_name_};
  for (const auto& file : files_) current.insert(file.first);
  for (const std::string& name : previous)
    if (IsPlainName(name) && current.count(name) == 0) fs::remove(dir / name, ec);
}

}  // namespace asapp::cli
