#include "emff/io/report_folder.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <stdio.h>  // renameat2 (glibc 2.28+, _GNU_SOURCE)
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string_view>

#include "emff/io/atomic_file.hpp"
#include "emff/io/output_error.hpp"

namespace emff::io {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kStagingTag = ".tmp-";

bool has_marker(const fs::path& folder) {
  std::error_code ec;
  return fs::is_regular_file(fs::symlink_status(folder / kReportMarker, ec));
}

bool all_digits(const std::string& s, std::size_t max_size) {
  return !s.empty() && s.size() <= max_size && s.find_first_not_of("0123456789") == std::string::npos;
}

/// The pid in a sibling's name ".<name>.tmp-<pid>" or ".<name>.tmp-<pid>-<k>" (the k-th try of that process), or -1.
long sibling_pid(const std::string& sibling, const std::string& name) {
  const std::string prefix = "." + name + std::string(kStagingTag);
  if (sibling.rfind(prefix, 0) != 0) return -1;
  const std::string rest = sibling.substr(prefix.size());
  const std::size_t dash = rest.find('-');
  const std::string pid = rest.substr(0, dash);
  if (!all_digits(pid, 9)) return -1;
  if (dash != std::string::npos && !all_digits(rest.substr(dash + 1), 3)) return -1;
  return std::stol(pid);
}

/// The identity of what is at `path`, without following a symbolic link; {0, 0} when nothing is there.
FolderIdentity identity_of(const fs::path& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return {};
  return {static_cast<unsigned long long>(st.st_dev), static_cast<unsigned long long>(st.st_ino)};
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
  // A new folder of our own: mkdir fails on anything already there (a folder, a file, a symbolic link), which is
  // then left alone and the next name tried. Nothing is removed or followed here.
  const std::string base =
      fmt::format(".{}{}{}", target_.filename().string(), kStagingTag, static_cast<long>(::getpid()));
  for (int attempt = 0; attempt < 100 && staging_.empty(); ++attempt) {
    const fs::path candidate = parent / (attempt == 0 ? base : fmt::format("{}-{}", base, attempt));
    if (::mkdir(candidate.c_str(), 0777) == 0) {
      staging_ = candidate;
      staging_identity_ = identity_of(candidate);
    } else if (errno != EEXIST) {
      throw OutputError(
          fmt::format("cannot create the staging folder {}: {}", candidate.string(), std::strerror(errno)));
    }
  }
  if (staging_.empty()) {
    throw OutputError(
        fmt::format("cannot create a staging folder beside {}: 100 names like {} are taken", target_.string(), base));
  }
  write_file_atomically(staging_ / kReportMarker, "emff report folder: emff replaces this folder as a whole\n");
}

ReportFolder::~ReportFolder() {
  if (committed_ || staging_.empty()) return;
  // Only the folder emff made: if something else now has the staging name (an exchange that could not be undone
  // left the user's folder there, or another process replaced it), it is left alone.
  if (identity_of(staging_) != staging_identity_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void ReportFolder::commit() {
  // The identity is taken before the check, so that whatever the check passed and the exchange swaps out must both
  // be this one folder.
  const FolderIdentity checked = identity_of(target_);
  require_replaceable_folder(target_);  // nothing else moved in meanwhile
  if (!checked.exists()) {
    // RENAME_NOREPLACE: if something appeared at the target since the check, it is not replaced.
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_NOREPLACE) != 0) {
      throw OutputError(
          fmt::format("cannot move {} to {}: {}", staging_.string(), target_.string(), std::strerror(errno)));
    }
    committed_ = true;
    return;
  }
  exchange_checked(staging_, target_, checked);
  committed_ = true;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);  // now the previous report; if it cannot be removed, the next run removes it
}

void exchange_checked(const fs::path& staging, const fs::path& target, FolderIdentity checked) {
  // One atomic step: the new report takes the target's name, the previous one the staging name.
  if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0) {
    throw OutputError(fmt::format("cannot exchange {} with {}: {} (the file system must support RENAME_EXCHANGE)",
                                  staging.string(), target.string(), std::strerror(errno)));
  }
  // What was swapped out must be the folder that was checked. If another process put something else there between
  // the check and the exchange, it is swapped back, untouched, and the report is refused.
  if (identity_of(staging) == checked) return;
  const bool restored = ::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0;
  throw OutputError(fmt::format(
      "--out {} was replaced by something else while the report was written; {}", target.string(),
      restored
          ? "it was put back untouched and no report was written"
          : fmt::format("it could not be put back ({}) and is now at {}", std::strerror(errno), staging.string())));
}

}  // namespace emff::io
