#include "emff/io/report_folder.hpp"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>  // renameat2 (glibc 2.28+, _GNU_SOURCE)
#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string_view>

#include "emff/io/atomic_file.hpp"
#include "emff/io/output_error.hpp"

namespace emff::io {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kStagingTag = ".tmp-", kOldTag = ".old-";

bool has_marker(const fs::path& folder) {
  std::error_code ec;
  return fs::is_regular_file(fs::symlink_status(folder / kReportMarker, ec));
}

/// The pid in a sibling's name ".<name>.tmp-<pid>" or ".<name>.old-<pid>", or -1.
long sibling_pid(const std::string& sibling, const std::string& name) {
  for (std::string_view tag : {kStagingTag, kOldTag}) {
    const std::string prefix = "." + name + std::string(tag);
    if (sibling.rfind(prefix, 0) != 0) continue;
    const std::string digits = sibling.substr(prefix.size());
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) return -1;
    return std::stol(digits);
  }
  return -1;
}

bool process_is_running(long pid) { return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM; }

/// Staging and old folders of earlier runs that were killed: emff's own (they carry the marker), of a process that
/// is gone. Anything else with such a name is left alone.
void remove_stale_siblings(const fs::path& target) {
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    const long pid = sibling_pid(entry.path().filename().string(), target.filename().string());
    if (pid <= 0 || pid == static_cast<long>(::getpid()) || process_is_running(pid)) continue;
    if (!fs::is_directory(fs::symlink_status(entry.path(), ec)) || !has_marker(entry.path())) continue;
    fs::remove_all(entry.path(), ec);  // best effort: a stale folder that cannot be removed harms nothing
  }
}

[[noreturn]] void refuse(const fs::path& target, const std::string& what) {
  throw std::invalid_argument(fmt::format(
      "--out {}: {}; emff only replaces a folder it made itself (one holding {}), an empty folder, or creates a new "
      "one. Choose another --out, or move that away",
      target.string(), what, kReportMarker));
}

}  // namespace

void require_replaceable_folder(const fs::path& target) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(target, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) {
    throw OutputError(fmt::format("cannot inspect --out {}: {}", target.string(), ec.message()));
  }
  if (!fs::exists(status)) return;
  if (fs::is_symlink(status)) refuse(target, "it is a symbolic link");
  if (!fs::is_directory(status)) refuse(target, "it is a file, not a folder");
  if (has_marker(target)) return;
  if (fs::is_empty(target, ec) && !ec) return;
  refuse(target, "it is a folder that emff did not make (it holds files and no marker)");
}

ReportFolder::ReportFolder(fs::path target) : target_(std::move(target)) {
  if (!target_.has_filename()) target_ = target_.parent_path();  // "out/paper/" names the folder "paper"
  if (target_.empty() || target_.filename() == "." || target_.filename() == "..") {
    refuse(target_, "it names no folder of its own");
  }
  require_replaceable_folder(target_);
  std::error_code ec;
  const fs::path parent = target_.parent_path().empty() ? fs::path(".") : target_.parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw OutputError(fmt::format("cannot create {}: {}", parent.string(), ec.message()));
  remove_stale_siblings(target_);
  staging_ = parent / fmt::format(".{}{}{}", target_.filename().string(), kStagingTag, static_cast<long>(::getpid()));
  fs::remove_all(staging_, ec);  // this pid's own leftover, if any
  fs::create_directories(staging_, ec);
  if (ec) throw OutputError(fmt::format("cannot create the staging folder {}: {}", staging_.string(), ec.message()));
  write_file_atomically(staging_ / kReportMarker, "emff report folder: emff replaces this folder as a whole\n");
}

ReportFolder::~ReportFolder() {
  if (committed_ || staging_.empty()) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void ReportFolder::commit() {
  require_replaceable_folder(target_);  // nothing else moved in meanwhile
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(target_, ec))) {
    if (::rename(staging_.c_str(), target_.c_str()) != 0) {
      throw OutputError(fmt::format("cannot move {} to {}: {}", staging_.string(), target_.string(), std::strerror(errno)));
    }
    committed_ = true;
    return;
  }
  // One atomic step: the new report takes the target's name, the previous one the staging name.
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
    throw OutputError(fmt::format("cannot exchange {} with {}: {} (the file system must support RENAME_EXCHANGE)",
                                  staging_.string(), target_.string(), std::strerror(errno)));
  }
  committed_ = true;
  fs::remove_all(staging_, ec);  // now the previous report; if it cannot be removed, the next run removes it
}

}  // namespace emff::io
