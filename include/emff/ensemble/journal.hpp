#pragma once
/// The journal of an ensemble run: a JSON Lines file that receives each finished task's record the moment it is
/// done, so that a crash, a kill or Ctrl-C loses no finished work and `--resume` continues where the run stopped.
/// Its first line is a header naming the run (the scenario as run, the command's options); a journal is continued
/// only by the run it names, and its header records the run's total, so that an unfinished journal is never taken for
/// a finished one. Each record line is written with one write(2) on an O_APPEND descriptor; a write that fails (a
/// full disk) is rolled back to the last whole record and ends the run; a last line cut by a kill is dropped on resume.
/// There is no fsync per record: a kill or crash of emff loses nothing finished, an OS crash may lose the last
/// records.
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

namespace emff::ensemble {

/// The journal exists but cannot be continued or replaced as asked: bad input for the CLI (exit 2).
class JournalRefused : public std::invalid_argument {
 public:
  explicit JournalRefused(const std::string& what) : std::invalid_argument(what) {}
};

/// What a journal file holds: its header (without the journal's marker; with "total") and its records by index.
struct JournalContents {
  nlohmann::json header;
  std::map<long, std::string> records;
};

class Journal {
 public:
  enum class Mode {
    kNew,     ///< start afresh; an existing journal is replaced only if its run was complete
    kResume,  ///< continue the journal of the same run (a missing journal starts afresh)
    kFresh,   ///< start afresh, discarding an existing (emff) journal even if its run is unfinished
  };

  /// Opens or creates `path` for a run of `total` tasks named by `header`. Refuses (JournalRefused) a file that is not
  /// an emff journal (it is never replaced), an unfinished journal in kNew, and in kResume a journal of another run
  /// (naming the first header key that differs). I/O failures are io::OutputError.
  Journal(const std::filesystem::path& path, const nlohmann::json& header, long total, Mode mode);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  /// The records on disk when the journal was opened (resume), by index.
  [[nodiscard]] const std::map<long, std::string>& resumed() const { return resumed_; }
  /// Appends one record line (a JSON object with "index"); thread-safe.
  void append(const std::string& line);
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

  /// The header and records of any emff journal (JournalRefused for a file that is not one).
  static JournalContents read(const std::filesystem::path& path);
  /// The text of a journal of `total` tasks named by `header` holding `records` (in index order).
  static std::string text(const nlohmann::json& header, long total, const std::map<long, std::string>& records);

  /// Every record of a journal file by index (header checked against `header`), the lines exactly as written.
  static std::map<long, std::string> read_records(const std::filesystem::path& path, const nlohmann::json& header);

 private:
  std::filesystem::path path_;
  std::map<long, std::string> resumed_;
  int fd_ = -1;
  bool failed_ = false;  ///< an append failed: the file was rolled back and takes no more
  std::mutex mutex_;
};

}  // namespace emff::ensemble
