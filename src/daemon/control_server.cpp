#include "divsnav/daemon/control_server.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exception>
#include <utility>

namespace divsnav::daemon {

namespace {

// Bytes read from one client per round, so that one busy client cannot starve the others.
constexpr std::size_t kReadChunkBytes = std::size_t{16} * 1024;
constexpr int kReadChunksPerRound = 4;
// Connections accepted per round.
constexpr int kAcceptsPerRound = 16;
constexpr int kListenBacklog = 16;

std::string errnoText(int error) {
  return std::strerror(error);
}

bool fillAddress(const std::filesystem::path& path, sockaddr_un& address) {
  const std::string& s = path.native();
  if (s.empty() || s.size() >= sizeof(address.sun_path)) {
    return false;
  }
  std::memset(&address, 0, sizeof(address));
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, s.c_str(), s.size() + 1);
  return true;
}

// What answers on the socket file at \a path: 0 a server, ECONNREFUSED nobody (stale), or the
// errno of the failed probe.
int probe(const sockaddr_un& address) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    return errno;
  }
  int result = 0;
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    // A listener whose backlog is full answers EAGAIN: it is alive all the same.
    result = errno == EAGAIN || errno == EINPROGRESS ? 0 : errno;
  }
  ::close(fd);
  return result;
}

}  // namespace

ControlServer::ControlServer(ControlHandler& handler, ControlServerOptions options)
    : handler_(handler), options_(options) {}

ControlServer::~ControlServer() {
  close();
  const int fd = stop_fd_.exchange(-1);
  if (fd >= 0) {
    ::close(fd);
  }
}

std::optional<std::string> ControlServer::startEventFd() {
  if (stop_fd_.load() >= 0) {
    return std::nullopt;
  }
  const int fd = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (fd < 0) {
    return "control socket: eventfd failed: " + errnoText(errno);
  }
  stop_fd_.store(fd);
  return std::nullopt;
}

std::optional<std::string> ControlServer::listen(const std::filesystem::path& path, mode_t mode) {
  if (listening()) {
    return "control socket: already listening";
  }
  sockaddr_un address{};
  if (!fillAddress(path, address)) {
    return "control socket path " + path.string() + " is empty or longer than " +
           std::to_string(sizeof(address.sun_path) - 1) + " bytes";
  }
  if (auto error = startEventFd()) {
    return error;
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      return path.string() + " exists and is not a socket; not replacing it";
    }
    const int answer = probe(address);
    if (answer == 0) {
      return "another divsd is running on " + path.string();
    }
    if (answer == ECONNREFUSED) {  // stale: left behind by a daemon that died
      if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
        return "cannot remove the stale socket " + path.string() + ": " + errnoText(errno);
      }
    } else if (answer != ENOENT) {
      return "cannot check the socket " + path.string() + ": " + errnoText(answer);
    }
  } else if (errno != ENOENT) {
    return "cannot check " + path.string() + ": " + errnoText(errno);
  }

  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    return "control socket: socket failed: " + errnoText(errno);
  }
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    const int error = errno;
    ::close(fd);
    if (error == EADDRINUSE) {
      return "another divsd is running on " + path.string();
    }
    return "cannot create the socket " + path.string() + ": " + errnoText(error);
  }
  // Nobody can connect before listen(), so the file's mode is right before anyone uses it.
  struct stat made {};
  if (::chmod(path.c_str(), mode) != 0 || ::lstat(path.c_str(), &made) != 0) {
    const int error = errno;
    ::close(fd);
    ::unlink(path.c_str());
    return "cannot set the mode of " + path.string() + ": " + errnoText(error);
  }
  if (::listen(fd, kListenBacklog) != 0) {
    const int error = errno;
    ::close(fd);
    ::unlink(path.c_str());
    return "cannot listen on " + path.string() + ": " + errnoText(error);
  }
  listen_fd_ = fd;
  path_ = path;
  socket_dev_ = made.st_dev;
  socket_ino_ = made.st_ino;
  return std::nullopt;
}

std::optional<std::string> ControlServer::adopt(int fd) {
  if (listening()) {
    if (fd >= 0) {
      ::close(fd);
    }
    return "control socket: already listening";
  }
  auto fail = [fd](const std::string& message) -> std::optional<std::string> {
    if (fd >= 0) {
      ::close(fd);
    }
    return "control socket (fd " + std::to_string(fd) + "): " + message;
  };
  if (fd < 0) {
    return fail("not a file descriptor");
  }
  int value = 0;
  socklen_t length = sizeof(value);
  if (::getsockopt(fd, SOL_SOCKET, SO_DOMAIN, &value, &length) != 0 || value != AF_UNIX) {
    return fail("not a Unix socket");
  }
  length = sizeof(value);
  if (::getsockopt(fd, SOL_SOCKET, SO_TYPE, &value, &length) != 0 || value != SOCK_STREAM) {
    return fail("not a stream socket");
  }
  length = sizeof(value);
  if (::getsockopt(fd, SOL_SOCKET, SO_ACCEPTCONN, &value, &length) != 0 || value == 0) {
    return fail("not listening");
  }
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): fcntl(2) is a variadic C API.
  const int flags = ::fcntl(fd, F_GETFL);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): fcntl(2) is a variadic C API.
  const bool non_blocking = flags >= 0 && ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) == 0;
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): fcntl(2) is a variadic C API.
  if (!non_blocking || ::fcntl(fd, F_SETFD, FD_CLOEXEC) != 0) {
    return fail("cannot make it non-blocking: " + errnoText(errno));
  }
  if (auto error = startEventFd()) {
    ::close(fd);
    return error;
  }
  listen_fd_ = fd;
  path_.clear();
  return std::nullopt;
}

void ControlServer::requestStop() {
  stop_.store(true, std::memory_order_release);
  const int fd = stop_fd_.load();
  if (fd >= 0) {
    const std::uint64_t one = 1;
    [[maybe_unused]] const auto written = ::write(fd, &one, sizeof(one));
  }
}

void ControlServer::clearStop() {
  stop_.store(false, std::memory_order_release);
  const int fd = stop_fd_.load();
  if (fd >= 0) {
    std::uint64_t count = 0;
    [[maybe_unused]] const auto got = ::read(fd, &count, sizeof(count));
  }
}

void ControlServer::close() {
  for (auto& client : clients_) {
    if (client.fd >= 0) {
      ::close(client.fd);
    }
  }
  clients_.clear();
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    listen_fd_ = -1;
  }
  if (!path_.empty()) {
    // Only our own file: a newer daemon may have replaced a socket it found stale.
    struct stat st {};
    if (::lstat(path_.c_str(), &st) == 0 && st.st_dev == socket_dev_ && st.st_ino == socket_ino_) {
      ::unlink(path_.c_str());
    }
    path_.clear();
  }
}

std::optional<std::string> ControlServer::run() {
  while (!stopRequested()) {
    if (auto error = runOnce(-1)) {
      return error;
    }
  }
  return std::nullopt;
}

std::optional<std::string> ControlServer::runOnce(int timeout_ms) {
  if (!listening()) {
    return "control socket: not listening";
  }
  if (stopRequested()) {
    return std::nullopt;
  }
  std::vector<pollfd> fds;
  fds.reserve(clients_.size() + 2);
  fds.push_back({stop_fd_.load(), POLLIN, 0});
  fds.push_back({listen_fd_, POLLIN, 0});
  for (const auto& client : clients_) {
    short events = 0;
    if (!client.closing) {
      events |= POLLIN;
    }
    if (client.output_sent < client.output.size()) {
      events |= POLLOUT;
    }
    fds.push_back({client.fd, events, 0});
  }
  const int ready = ::poll(fds.data(), fds.size(), timeout_ms);
  if (ready < 0) {
    if (errno == EINTR) {
      return std::nullopt;
    }
    return "control socket: poll failed: " + errnoText(errno);
  }
  if (ready == 0 || stopRequested()) {
    return std::nullopt;
  }
  // clients_ and fds[2...] correspond one to one until acceptClients() appends.
  const std::size_t polled = clients_.size();
  for (std::size_t i = 0; i < polled; ++i) {
    Client& client = clients_[i];
    const short revents = fds[i + 2].revents;
    if (revents == 0 || client.fd < 0) {
      continue;
    }
    if ((revents & POLLNVAL) != 0) {
      drop(client);
      continue;
    }
    if ((revents & POLLOUT) != 0) {
      flush(client);
    }
    if (client.fd >= 0 && (revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
      if (client.closing) {
        drop(client);  // hung up before taking its last replies
      } else {
        readClient(client);
      }
    }
  }
  if ((fds[1].revents & POLLIN) != 0) {
    acceptClients();
  }
  clients_.erase(
      std::remove_if(clients_.begin(), clients_.end(), [](const Client& c) { return c.fd < 0; }),
      clients_.end());
  return std::nullopt;
}

void ControlServer::acceptClients() {
  for (int i = 0; i < kAcceptsPerRound; ++i) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      return;  // EAGAIN: no one else waiting; anything else: the next round tries again
    }
    std::size_t connected = 0;
    for (const auto& c : clients_) {
      connected += c.fd >= 0 ? 1 : 0;
    }
    if (connected >= options_.max_clients) {
      const std::string line = errorReply(
          std::nullopt,
          refused("too many control clients (" + std::to_string(options_.max_clients) + ")"));
      [[maybe_unused]] const auto sent =
          ::send(fd, line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      ::close(fd);
      ++dropped_clients_;
      continue;
    }
    Client client;
    client.fd = fd;
    clients_.push_back(std::move(client));
  }
}

void ControlServer::readClient(Client& client) {
  char buffer[kReadChunkBytes];
  for (int chunk = 0; chunk < kReadChunksPerRound && client.fd >= 0 && !client.closing; ++chunk) {
    const ssize_t got = ::recv(client.fd, buffer, sizeof(buffer), MSG_DONTWAIT);
    if (got < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
        return;
      }
      drop(client);
      return;
    }
    if (got == 0) {
      // The client has sent everything (it may still read): its partial line is forgotten,
      // what it is owed is sent, then the connection closes.
      client.input.clear();
      client.closing = true;
      flush(client);
      return;
    }
    client.input.append(buffer, static_cast<std::size_t>(got));
    processLines(client);
    if (static_cast<std::size_t>(got) < sizeof(buffer)) {
      return;
    }
  }
}

void ControlServer::processLines(Client& client) {
  std::size_t begin = 0;
  while (client.fd >= 0 && !client.closing) {
    const std::size_t end = client.input.find('\n', begin);
    if (end == std::string::npos) {
      break;
    }
    const std::string_view line(client.input.data() + begin, end + 1 - begin);
    begin = end + 1;
    if (line == "\n" || line == "\r\n") {
      continue;
    }
    std::optional<std::int64_t> id;
    auto parsed = parseRequest(line, &id);
    if (auto* error = std::get_if<ControlError>(&parsed)) {
      const bool too_large = error->code == ErrorCode::kTooLarge;
      queue(client, errorReply(id, *error));
      if (too_large && client.fd >= 0) {
        client.closing = true;
        ++dropped_clients_;
      }
      continue;
    }
    const auto& request = std::get<ControlRequest>(parsed);
    ControlReply reply;
    try {
      reply = handler_.handle(request);
    } catch (const std::exception& e) {
      reply = ControlError{ErrorCode::kInternal, std::string("handler failed: ") + e.what()};
    } catch (...) {
      reply = ControlError{ErrorCode::kInternal, "handler failed"};
    }
    queue(client, replyLine(request.id, reply));
  }
  if (client.fd < 0) {
    return;
  }
  if (client.closing) {
    client.input.clear();
  } else {
    client.input.erase(0, begin);
    // A partial line already past the limit (+1 for a '\r' before its '\n') will never do.
    if (client.input.size() > kMaxRequestBytes + 1) {
      client.input.clear();
      queue(client, errorReply(std::nullopt, {ErrorCode::kTooLarge,
                                              "request longer than " +
                                                  std::to_string(kMaxRequestBytes) + " bytes"}));
      if (client.fd >= 0) {
        client.closing = true;
        ++dropped_clients_;
      }
    }
  }
  if (client.closing && client.fd >= 0) {
    // A dropped client gets what the socket takes now, and no more waiting.
    flush(client);
    if (client.fd >= 0) {
      ::close(client.fd);
      client.fd = -1;
    }
  }
}

void ControlServer::queue(Client& client, const std::string& line) {
  if (client.fd < 0) {
    return;
  }
  const std::size_t pending = client.output.size() - client.output_sent;
  if (pending + line.size() > options_.max_pending_output_bytes) {
    ++dropped_clients_;  // it does not read what it asks for
    drop(client);
    return;
  }
  if (client.output_sent > 0 && client.output_sent == client.output.size()) {
    client.output.clear();
    client.output_sent = 0;
  }
  client.output += line;
  flush(client);
}

void ControlServer::flush(Client& client) {
  while (client.fd >= 0 && client.output_sent < client.output.size()) {
    const ssize_t sent =
        ::send(client.fd, client.output.data() + client.output_sent,
               client.output.size() - client.output_sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (sent < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
        break;
      }
      drop(client);
      return;
    }
    client.output_sent += static_cast<std::size_t>(sent);
  }
  if (client.fd < 0) {
    return;
  }
  if (client.output_sent == client.output.size()) {
    client.output.clear();
    client.output_sent = 0;
    if (client.closing && client.input.empty()) {
      drop(client);
    }
  } else if (client.output_sent > client.output.size() / 2) {
    client.output.erase(0, client.output_sent);
    client.output_sent = 0;
  }
}

void ControlServer::drop(Client& client) {
  if (client.fd >= 0) {
    ::close(client.fd);
    client.fd = -1;
  }
  client.input.clear();
  client.output.clear();
  client.output_sent = 0;
}

}  // namespace divsnav::daemon
