#pragma once
/// A folder that emff writes as a whole (the report of `emff reproduce`): built in a hidden staging sibling and
/// swapped in only when complete, by one atomic exchange, so that there is never a moment without a report. emff only
/// ever replaces a folder it made itself: each carries a marker file, and anything else at the target is refused.
#include <filesystem>
#include <string>

namespace emff::io {

/// The marker's file name inside every folder emff made (and inside its staging folders).
inline constexpr const char* kReportMarker = ".emff-report";

/// The rules for a target: absent, an empty directory, or a directory holding the marker. Throws
/// std::invalid_argument (bad input) naming the path and what is there otherwise: a regular file, a symbolic link, a
/// directory emff did not make (the working directory, a folder with a user's files).
void require_replaceable_folder(const std::filesystem::path& target);

/// What a path names, without following a symbolic link (device and inode); {0, 0} when nothing is there.
struct FolderIdentity {
  unsigned long long device = 0, inode = 0;
  [[nodiscard]] bool exists() const { return inode != 0; }
  bool operator==(const FolderIdentity&) const = default;
};

/// The exchange of ReportFolder::commit: swaps `staging` and `target` in one step, then checks that what is now at
/// `staging` is the folder identified as `checked` (the target that was checked). If not (another process replaced
/// the target in between), swaps back and throws OutputError: nothing that was not checked is ever removed.
void exchange_checked(const std::filesystem::path& staging, const std::filesystem::path& target,
                      FolderIdentity checked);

class ReportFolder {
 public:
  /// Checks the target (require_replaceable_folder), removes stale staging folders beside it that emff made in
  /// processes that no longer run, and creates a new staging folder with the marker (mkdir, never reusing or removing
  /// what is there: a taken name is skipped). Throws OutputError when the parent cannot be written.
  explicit ReportFolder(std::filesystem::path target);
  ~ReportFolder();  ///< removes the staging folder unless committed (an exception, an interruption), if still its own
  ReportFolder(const ReportFolder&) = delete;
  ReportFolder& operator=(const ReportFolder&) = delete;

  [[nodiscard]] const std::filesystem::path& staging() const { return staging_; }
  [[nodiscard]] const std::filesystem::path& target() const { return target_; }

  /// Puts the staging folder in place of the target in one step (exchange_checked when the target exists, renameat2
  /// RENAME_NOREPLACE otherwise), then removes the previous report. The target is checked again first, and what the
  /// exchange swapped out must be what was checked. Throws OutputError.
  void commit();

 private:
  std::filesystem::path target_, staging_;
  FolderIdentity staging_identity_;  ///< the folder mkdir made: the only one the destructor removes
  bool committed_ = false;
};

}  // namespace emff::io
