#include "emff/ensemble/journal.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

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
  std::uintmax_t good_bytes = 0;  ///< the header and every complete record line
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
      c.good_bytes = line.size() + 1;
      continue;
    }
    // A line cut by a kill (no newline, or not a JSON object with an index) ends what can be trusted.
    if (!complete || j.is_discarded() || !j.is_object() || !j.contains("index") || !j["index"].is_number_integer()) {
      break;
    }
    c.records[j["index"].get<long>()] = line;
    c.good_bytes += line.size() + 1;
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
  std::error_code ec;
  const bool exists = std::filesystem::exists(std::filesystem::symlink_status(path, ec));
  bool start_afresh = true;
  if (exists) {
    if (!std::filesystem::is_regular_file(std::filesystem::symlink_status(path, ec))) {
      throw JournalRefused(fmt::format("{} exists and is not a regular file: emff leaves it alone", path.string()));
    }
    const Contents c = read_contents(path);
    if (!c.is_journal) {
      throw JournalRefused(fmt::format("{} exists and is not an emff journal: emff does not replace it (choose another "
                                       "--out, or remove it yourself)",
                                       path.string()));
    }
    const bool same_run = first_difference(c.header, head).empty();
    if (mode == Mode::kResume) {
      if (!same_run) {
        throw JournalRefused(fmt::format("--resume: {} belongs to another run (its {} differs from this command's); "
                                         "run the same command as before, or --fresh to discard it",
                                         path.string(), first_difference(c.header, head)));
      }
      resumed_ = c.records;
      start_afresh = false;
      // Drop a cut last line, so that the next record starts on a line of its own.
      std::filesystem::resize_file(path, c.good_bytes, ec);
      if (ec) throw io::OutputError(fmt::format("cannot trim the journal {}: {}", path.string(), ec.message()));
    } else if (mode == Mode::kNew && static_cast<long>(c.records.size()) < total) {
      throw JournalRefused(fmt::format("{} holds {} finished task(s) of an unfinished run: --resume continues it, "
                                       "--fresh discards it",
                                       path.string(), c.records.size()));
    }
  }
  if (start_afresh) io::write_file_atomically(path, head.dump() + "\n");  // replaces only an emff journal
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw io::OutputError(fmt::format("cannot open the journal {}: {}", path.string(), std::strerror(errno)));
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

void Journal::append(const std::string& line) {
  const std::string text = line + "\n";
  const std::lock_guard<std::mutex> lock(mutex_);
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw io::OutputError(fmt::format("cannot append to the journal {}: {}", path_.string(), std::strerror(errno)));
    written += static_cast<std::size_t>(n);
  }
}

std::map<long, std::string> Journal::read_records(const std::filesystem::path& path, const nlohmann::json& header) {
  nlohmann::json head = header;
  head[kMarker] = 1;
  const Contents c = read_contents(path);
  if (!c.is_journal || !first_difference(c.header, head).empty()) {
    throw io::OutputError(fmt::format("the journal {} changed under the run", path.string()));
  }
  return c.records;
}

}  // namespace emff::ensemble
