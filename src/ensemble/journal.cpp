#include "emff/ensemble/journal.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "emff/io/atomic_file.hpp"
#include "emff/io/output_error.hpp"

namespace emff::ensemble {
namespace {

constexpr const char* kMarker = "emff_journal";

struct Contents {
  bool is_journal = false;
  nlohmann::json header;
  std::map<long, std::string> records;
  std::uintmax_t complete_bytes = 0;  ///< up to the end of the last line that ends with a newline
};

Contents read_contents(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io::OutputError(fmt::format("cannot read the journal {}: {}", path.string(), std::strerror(errno)));
  Contents c;
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    const bool complete = !in.eof();  // the line ended with '\n'
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (first) {
      first = false;
      if (!complete || j.is_discarded() || !j.is_object() || !j.contains(kMarker)) return c;
      c.is_journal = true;
      c.header = j;
      c.complete_bytes = line.size() + 1;
      continue;
    }
    if (!complete) break;  // a last line cut by a kill: trimmed on resume
    c.complete_bytes += line.size() + 1;
    // A complete line that is not a record (it cannot come from emff, which rolls back a failed write) is skipped,
    // never a reason to drop the records after it.
    if (j.is_discarded() || !j.is_object() || !j.contains("index") || !j["index"].is_number_integer()) continue;
    c.records[j["index"].get<long>()] = line;
  }
  return c;
}

std::string first_difference(const nlohmann::json& a, const nlohmann::json& b) {
  for (const auto& [key, value] : a.items()) {
    if (!b.contains(key)) return fmt::format("{} (only in the journal)", key);
    if (b[key] != value) return key;
  }
  for (const auto& [key, value] : b.items()) {
    if (!a.contains(key)) return fmt::format("{} (not in the journal)", key);
  }
  return "";
}

}  // namespace

Journal::Journal(const std::filesystem::path& path, const nlohmann::json& header, long total, Mode mode) : path_(path) {
  nlohmann::json head = header;
  head[kMarker] = 1;
  head["total"] = total;
  std::error_code ec;
  const bool exists = std::filesystem::exists(std::filesystem::symlink_status(path, ec));
  bool start_afresh = true;
  if (exists) {
    if (!std::filesystem::is_regular_file(std::filesystem::symlink_status(path, ec))) {
      throw JournalRefused(fmt::format("{} exists and is not a regular file: emff leaves it alone", path.string()));
    }
    const Contents c = read_contents(path);
    if (!c.is_journal) {
      throw JournalRefused(
          fmt::format("{} exists and is not an emff journal: emff does not replace it (choose another "
                      "--out, or remove it yourself)",
                      path.string()));
    }
    const bool same_run = first_difference(c.header, head).empty();
    if (mode == Mode::kResume) {
      if (!same_run) {
        throw JournalRefused(
            fmt::format("--resume: {} belongs to another run (its {} differs from this command's); "
                        "run the same command as before, or --fresh to discard it",
                        path.string(), first_difference(c.header, head)));
      }
      resumed_ = c.records;
      start_afresh = false;
      // Drop a cut last line, so that the next record starts on a line of its own.
      std::filesystem::resize_file(path, c.complete_bytes, ec);
      if (ec) throw io::OutputError(fmt::format("cannot trim the journal {}: {}", path.string(), ec.message()));
    } else if (mode == Mode::kNew) {
      // Complete means complete for the run that wrote it: its own total, every index 0 .. total-1 present.
      const long old_total =
          c.header.contains("total") && c.header["total"].is_number_integer() ? c.header["total"].get<long>() : -1;
      // A shard's journal is complete with its own tasks (index = shard modulo count).
      long shard_index = 0, shard_count = 1;
      if (c.header.contains("shard") && c.header["shard"].is_object()) {
        shard_index = c.header["shard"].value("index", 1L) - 1;
        shard_count = std::max(1L, c.header["shard"].value("count", 1L));
      }
      long present = 0, expected = 0;
      for (long i = 0; i < old_total; ++i) {
        if (i % shard_count != shard_index) continue;
        ++expected;
        present += c.records.count(i) ? 1 : 0;
      }
      if (old_total < 0 || present < expected) {
        throw JournalRefused(fmt::format(
            "{} holds {} finished task(s) of an unfinished run{}: --resume continues it "
            "(the same command), --fresh discards it",
            path.string(), c.records.size(), old_total >= 0 ? fmt::format(" of {}", old_total) : std::string()));
      }
    }
  }
  if (start_afresh) io::write_file_atomically(path, head.dump() + "\n");  // replaces only an emff journal
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0)
    throw io::OutputError(fmt::format("cannot open the journal {}: {}", path.string(), std::strerror(errno)));
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

void Journal::append(const std::string& line) {
  const std::string text = line + "\n";
  const std::lock_guard<std::mutex> lock(mutex_);
  if (failed_) throw io::OutputError(fmt::format("the journal {} could not be written before", path_.string()));
  const off_t before = ::lseek(fd_, 0, SEEK_END);
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      // Roll back to the last whole record (a full disk, a file size limit), and refuse every later append: the
      // journal stays a list of whole records, and --resume continues from it.
      const int error = n < 0 ? errno : ENOSPC;
      failed_ = true;
      if (before >= 0 && ::ftruncate(fd_, before) != 0) {
        // nothing more to do: a cut last line is dropped on resume
      }
      throw io::OutputError(fmt::format("cannot append to the journal {}: {}", path_.string(), std::strerror(error)));
    }
    written += static_cast<std::size_t>(n);
  }
}

JournalContents Journal::read(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(std::filesystem::symlink_status(path, ec))) {
    throw JournalRefused(fmt::format("{} is not a regular file", path.string()));
  }
  Contents c = read_contents(path);
  if (!c.is_journal) throw JournalRefused(fmt::format("{} is not an emff journal", path.string()));
  c.header.erase(kMarker);
  return {std::move(c.header), std::move(c.records)};
}

std::string Journal::text(const nlohmann::json& header, long total, const std::map<long, std::string>& records) {
  nlohmann::json head = header;
  head[kMarker] = 1;
  head["total"] = total;
  std::string out = head.dump() + "\n";
  for (const auto& [index, line] : records) out += line + "\n";
  return out;
}

std::map<long, std::string> Journal::read_records(const std::filesystem::path& path, const nlohmann::json& header) {
  nlohmann::json head = header;
  head[kMarker] = 1;
  const Contents c = read_contents(path);
  if (c.header.contains("total")) head["total"] = c.header["total"];
  if (!c.is_journal || !first_difference(c.header, head).empty()) {
    throw io::OutputError(fmt::format("the journal {} changed under the run", path.string()));
  }
  return c.records;
}

}  // namespace emff::ensemble
