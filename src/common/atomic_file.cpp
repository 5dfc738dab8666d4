#include "divsnav/common/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <utility>

namespace divsnav::common {
namespace fs = std::filesystem;
namespace {

/// The system's reason for \a error_number (strerror_r: thread-safe, unlike strerror).
std::string reason(int error_number) {
  char buffer[256];
  // GNU strerror_r (g++ defines _GNU_SOURCE): returns the message, in buffer or static.
  return ::strerror_r(error_number, buffer, sizeof buffer);
}

std::string failure(const fs::path& target, const std::string& what, int error_number) {
  return "cannot write " + target.string() + ": " + what + ": " + reason(error_number);
}

/// The directory holding \a path, "." for a bare name.
fs::path directoryOf(const fs::path& path) {
  const fs::path parent = path.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

/// A name for the temporary file, unique within this process, hidden from globs ("*.png").
fs::path temporaryFor(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  // Appended piece by piece: GCC 12's -Wrestrict misfires on "." + std::string at -O3.
  std::string name = ".";
  name += target.filename().string();
  name += ".tmp.";
  name += std::to_string(::getpid());
  name += '.';
  name += std::to_string(counter++);
  return directoryOf(target) / name;
}

}  // namespace

AtomicFileWriter::~AtomicFileWriter() {
  discard();
}

AtomicFileWriter::AtomicFileWriter(AtomicFileWriter&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      target_(std::move(other.target_)),
      temporary_(std::move(other.temporary_)) {}

AtomicFileWriter& AtomicFileWriter::operator=(AtomicFileWriter&& other) noexcept {
  if (this != &other) {
    discard();
    fd_ = std::exchange(other.fd_, -1);
    target_ = std::move(other.target_);
    temporary_ = std::move(other.temporary_);
  }
  return *this;
}

std::optional<std::string> AtomicFileWriter::open(const fs::path& path) {
  discard();
  target_ = path;
  if (path.empty() || !path.has_filename()) {
    return "cannot write '" + path.string() + "': not a file name";
  }
  temporary_ = temporaryFor(path);
  int fd = -1;
  do {
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): open(2) is variadic for its mode.
    fd = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    return failure(path, "cannot create the temporary file " + temporary_.string(), errno);
  }
  fd_ = fd;
  return std::nullopt;
}

std::optional<std::string> AtomicFileWriter::append(std::span<const std::byte> data) {
  if (!isOpen()) {
    return "cannot write " + target_.string() + ": the writer is not open";
  }
  while (!data.empty()) {
    const ssize_t n = ::write(fd_, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      return fail(failure(target_, "writing " + temporary_.string(), errno));
    }
    data = data.subspan(static_cast<std::size_t>(n));
  }
  return std::nullopt;
}

std::optional<std::string> AtomicFileWriter::append(std::string_view text) {
  return append(std::as_bytes(std::span<const char>(text.data(), text.size())));
}

std::optional<std::string> AtomicFileWriter::commit() {
  if (!isOpen()) {
    return "cannot write " + target_.string() + ": the writer is not open";
  }
  // The data must be on disk before the rename makes it visible under the target's name, or a
  // power loss could leave the target renamed but empty.
  if (::fsync(fd_) != 0) {
    return fail(failure(target_, "fsync of " + temporary_.string(), errno));
  }
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0 && errno != EINTR) {
    const int e = errno;
    ::unlink(temporary_.c_str());
    return failure(target_, "closing " + temporary_.string(), e);
  }
  if (::rename(temporary_.c_str(), target_.c_str()) != 0) {
    const int e = errno;
    ::unlink(temporary_.c_str());
    return failure(target_, "renaming " + temporary_.string() + " over it", e);
  }
  // The rename itself is durable only once the directory is.
  const fs::path directory = directoryOf(target_);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): open(2) is variadic for its mode.
  const int dir_fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0) {
    return failure(target_, "replaced, but opening its directory to fsync it", errno);
  }
  const int synced = ::fsync(dir_fd);
  const int e = errno;
  ::close(dir_fd);
  if (synced != 0) {
    return failure(target_, "replaced, but the fsync of its directory", e);
  }
  return std::nullopt;
}

void AtomicFileWriter::discard() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
    ::unlink(temporary_.c_str());
  }
}

std::optional<std::string> AtomicFileWriter::fail(std::string error) {
  discard();
  return error;
}

std::optional<std::string> writeFileAtomically(const fs::path& path,
                                               std::span<const std::byte> data) {
  AtomicFileWriter writer;
  if (auto error = writer.open(path)) {
    return error;
  }
  if (auto error = writer.append(data)) {
    return error;
  }
  return writer.commit();
}

std::optional<std::string> writeFileAtomically(const fs::path& path, std::string_view text) {
  return writeFileAtomically(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

}  // namespace divsnav::common
