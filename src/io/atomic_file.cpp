#include "emff/io/atomic_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "emff/io/output_error.hpp"

namespace emff::io {

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path parent = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) throw OutputError(fmt::format("cannot create directory {}: {}", parent.string(), ec.message()));
  // mkstemp replaces the six trailing placeholder characters with a unique suffix.
  std::string temporary = (parent / fmt::format(".{}.{}", path.filename().string(), std::string(6, 'X'))).string();
  const int fd = ::mkstemp(temporary.data());
  if (fd < 0)
    throw OutputError(fmt::format("cannot create a temporary file in {}: {}", parent.string(), std::strerror(errno)));
  auto fail = [&](const char* what) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    ::unlink(temporary.c_str());
    throw OutputError(fmt::format("cannot write {} ({} {}): {}", path.string(), what, temporary, reason));
  };
  std::size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fchmod(fd, 0644) != 0) fail("chmod");
  if (::fsync(fd) != 0) fail("fsync");
  if (::close(fd) != 0) {
    ::unlink(temporary.c_str());
    throw OutputError(fmt::format("cannot close {}: {}", temporary, std::strerror(errno)));
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(temporary.c_str());
    throw OutputError(fmt::format("cannot move {} to {}: {}", temporary, path.string(), reason));
  }
}

}  // namespace emff::io
