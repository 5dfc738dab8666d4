#pragma once

// A blocking test client for the control socket: connect, send raw bytes, read reply lines
// with a timeout. Header-only, for tests of ControlServer, divsctl and divsd.

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace divsnav::daemon::testing {

/// \brief One connection to a control socket. Not thread-safe; copying disabled.
class ControlTestClient {
 public:
  ControlTestClient() = default;
  ~ControlTestClient() { close(); }
  ControlTestClient(const ControlTestClient&) = delete;
  ControlTestClient& operator=(const ControlTestClient&) = delete;

  /// \brief Connects to the socket at \a path; false (errno kept) when that fails.
  bool connect(const std::filesystem::path& path) {
    close();
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    const std::string& s = path.native();
    if (s.size() >= sizeof(address.sun_path)) {
      return false;
    }
    std::memcpy(address.sun_path, s.c_str(), s.size() + 1);
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) {
      return false;
    }
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
      const int error = errno;
      close();
      errno = error;
      return false;
    }
    buffer_.clear();
    eof_ = false;
    return true;
  }

  /// \brief Writes all of \a bytes (blocking); false when the server is gone.
  bool send(std::string_view bytes) {
    while (!bytes.empty()) {
      const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
      if (n < 0) {
        if (errno == EINTR) {
          continue;
        }
        return false;
      }
      bytes.remove_prefix(static_cast<std::size_t>(n));
    }
    return true;
  }

  /// \brief The next line (without '\n'), or std::nullopt on timeout or end of stream (then
  /// eof() says which).
  std::optional<std::string> readLine(int timeout_ms = 5000) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const auto end = buffer_.find('\n');
      if (end != std::string::npos) {
        std::string line = buffer_.substr(0, end);
        buffer_.erase(0, end + 1);
        return line;
      }
      if (eof_ || fd_ < 0) {
        return std::nullopt;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            deadline - std::chrono::steady_clock::now())
                            .count();
      if (left <= 0) {
        return std::nullopt;
      }
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) {
        continue;
      }
      char chunk[65536];
      const ssize_t n = ::recv(fd_, chunk, sizeof(chunk), 0);
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n <= 0) {  // end of stream, or reset by the server (after its last reply)
        eof_ = true;
        continue;
      }
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  /// \brief True once the server closed the connection and every line before was read; waits
  /// up to \a timeout_ms for it. A line still unread makes it false.
  bool closedByServer(int timeout_ms = 5000) {
    if (readLine(timeout_ms)) {
      return false;
    }
    return eof_;
  }

  /// \brief True when the end of stream has been seen.
  [[nodiscard]] bool eof() const { return eof_; }
  [[nodiscard]] int fd() const { return fd_; }

  void close() {
    if (fd_ >= 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }

 private:
  int fd_ = -1;
  std::string buffer_;
  bool eof_ = false;
};

}  // namespace divsnav::daemon::testing
