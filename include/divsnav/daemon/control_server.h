#pragma once

// The daemon's control socket: a Unix stream socket (never a network one) that answers the
// requests of control_protocol.h, one line each, through a ControlHandler.

#include <sys/types.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "divsnav/daemon/control_protocol.h"

namespace divsnav::daemon {

/// \brief Answers the requests that passed parseRequest(). Called on the server's thread only,
/// one request at a time, in the order each client sent them. An exception it throws becomes an
/// `internal` error reply (the server carries on).
class ControlHandler {
 public:
  virtual ~ControlHandler() = default;
  ControlHandler() = default;
  ControlHandler(const ControlHandler&) = delete;
  ControlHandler& operator=(const ControlHandler&) = delete;
  ControlHandler(ControlHandler&&) = delete;
  ControlHandler& operator=(ControlHandler&&) = delete;
  /// \brief The result (any JSON, usually an object) or the error to send back for \a request.
  virtual ControlReply handle(const ControlRequest& request) = 0;
};

/// \brief Limits of a ControlServer.
struct ControlServerOptions {
  /// Clients connected at once; one more gets a `refused` reply and is closed.
  std::size_t max_clients = 64;
  /// Replies waiting for a client that does not read them, in bytes; a client whose replies
  /// would pass this is dropped (a reply is at most kMaxReplyBytes, so at least one fits).
  std::size_t max_pending_output_bytes = 2 * kMaxReplyBytes;
};

/// \brief The control thread's server: accepts clients on a Unix stream socket, reads their
/// request lines, asks the handler and writes the replies; never blocks on a client.
///
/// States: closed (constructed, or after close()) → listening (listen() or adopt()) → closed.
/// runOnce()/run() serve while listening. Per client: bytes accumulate until '\n'; each line
/// is parsed and answered in order (an empty line is ignored). A malformed line gets its error
/// reply and the connection stays; a line longer than kMaxRequestBytes (or a partial one that
/// grows past it) gets a `too_large` reply and the client is dropped; a client that does not
/// read its replies is dropped once max_pending_output_bytes wait for it. A client that closes
/// mid-line is forgotten together with its partial line.
///
/// Thread safety: everything but requestStop() belongs to one thread (the control thread; not
/// real-time: it allocates and does I/O). requestStop() may be called from any thread and from
/// a signal handler. Copying is disabled.
class ControlServer {
 public:
  /// \brief A closed server that will answer through \a handler (borrowed: it must outlive
  /// the server). No I/O.
  explicit ControlServer(ControlHandler& handler, ControlServerOptions options = {});
  /// \brief close().
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;
  ControlServer(ControlServer&&) = delete;
  ControlServer& operator=(ControlServer&&) = delete;

  /// \brief Creates the socket at \a path (normally RUNTIME_DIR/divsd.sock), mode \a mode,
  /// and listens. An existing socket file that a server answers on is left alone: the error
  /// says "another divsd is running on PATH"; a stale one (connection refused) is replaced. A
  /// file there that is not a socket is an error. The directory must exist.
  /// \return std::nullopt when listening, else one line saying why not (the server stays closed)
  [[nodiscard]] std::optional<std::string> listen(const std::filesystem::path& path,
                                                  mode_t mode = 0660);
  /// \brief Serves on \a fd, an already listening AF_UNIX stream socket (systemd socket
  /// activation), which the server then owns (closed by close(), even on failure). The socket
  /// file is not the server's: close() leaves it in place.
  /// \return std::nullopt when serving, else why not
  [[nodiscard]] std::optional<std::string> adopt(int fd);

  /// \brief Waits up to \a timeout_ms (-1: no limit) for something to do, then does it:
  /// accepts clients, reads, answers, writes. Returns early when requestStop() is called.
  /// \return std::nullopt, or why serving cannot go on (the server is not listening, or
  ///   poll() failed)
  [[nodiscard]] std::optional<std::string> runOnce(int timeout_ms);
  /// \brief runOnce() until requestStop() (returns std::nullopt) or an error (returns it).
  /// Does not close: the caller calls close() (or the destructor does).
  [[nodiscard]] std::optional<std::string> run();
  /// \brief Makes run() return, and a runOnce() in progress return early; sticky until
  /// clearStop(). Thread-safe and async-signal-safe.
  void requestStop();
  /// \brief Forgets a requestStop() so that run() serves again. Server thread only.
  void clearStop();
  /// \brief True once requestStop() was called (and clearStop() not since). Thread-safe.
  [[nodiscard]] bool stopRequested() const { return stop_.load(std::memory_order_acquire); }

  /// \brief Disconnects every client, closes the listening socket and removes the socket file
  /// if listen() made it and it is still that file (not one a newer daemon put there).
  void close();

  /// \brief True between a successful listen()/adopt() and close().
  [[nodiscard]] bool listening() const { return listen_fd_ >= 0; }
  /// \brief The socket file listen() made (empty for adopt() or when closed).
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// \brief Clients connected now.
  [[nodiscard]] std::size_t clientCount() const { return clients_.size(); }
  /// \brief Clients dropped so far (too_large, not reading their replies, too many clients).
  [[nodiscard]] std::uint64_t droppedClients() const { return dropped_clients_; }

 private:
  struct Client {
    int fd = -1;
    std::string input;
    std::string output;
    std::size_t output_sent = 0;  // bytes of output already written
    bool closing = false;         // flush what can be flushed, then close
  };

  [[nodiscard]] std::optional<std::string> startEventFd();
  void acceptClients();
  void readClient(Client& client);
  void processLines(Client& client);
  void queue(Client& client, const std::string& line);
  static void flush(Client& client);
  static void drop(Client& client);

  ControlHandler& handler_;
  ControlServerOptions options_;
  int listen_fd_ = -1;
  std::atomic<int> stop_fd_{-1};  // eventfd: requestStop() writes, runOnce() polls; kept until
                                  // the destructor so that requestStop() never races close()
  std::filesystem::path path_;
  dev_t socket_dev_ = 0;  // identity of the socket file listen() made
  ino_t socket_ino_ = 0;
  std::vector<Client> clients_;
  std::atomic<bool> stop_{false};
  std::uint64_t dropped_clients_ = 0;
};

}  // namespace divsnav::daemon
