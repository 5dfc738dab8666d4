#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace divsnav::daemon {

/// \brief Directories given on divsd's command line (`--state-dir`, `--runtime-dir`,
/// `--logs-dir`); empty ones are not given.
struct PathOptions {
  std::string state_dir;
  std::string runtime_dir;
  std::string logs_dir;
};

/// \brief Where the daemon keeps what (DESIGN.md §4).
struct DaemonPaths {
  std::filesystem::path state_dir;    ///< routes live here (STATE_DIR/routes/)
  std::filesystem::path runtime_dir;  ///< the control socket lives here
  std::filesystem::path logs_dir;     ///< finalized flight-recorder segments (*.mcap)

  /// \brief RUNTIME_DIR/divsd.sock.
  [[nodiscard]] std::filesystem::path socket() const { return runtime_dir / "divsd.sock"; }
  /// \brief STATE_DIR/routes.
  [[nodiscard]] std::filesystem::path routesDir() const { return state_dir / "routes"; }
  /// \brief STATE_DIR/routes/NAME.divsroute (\a name must pass routeNameError()).
  [[nodiscard]] std::filesystem::path routeFile(std::string_view name) const;
};

/// \brief Reads an environment variable: nullptr when unset (::getenv's contract).
using EnvironmentLookup = const char* (*)(const char* name);

/// \brief The daemon's directories: each from its command-line option, else from systemd's
/// `$STATE_DIRECTORY`, `$RUNTIME_DIRECTORY`, `$LOGS_DIRECTORY` (the first of a
/// colon-separated list), else `/var/lib/divsd`, `/run/divsd`, `/var/log/divsd`. Pure: no
/// file-system access; \a environment defaults to ::getenv.
[[nodiscard]] DaemonPaths resolvePaths(const PathOptions& options,
                                       EnvironmentLookup environment = nullptr);

/// \brief Why \a name cannot name a route (one sentence), or std::nullopt when it can:
/// `[A-Za-z0-9_-]{1,64}` and not "latest" (which `replay start latest` means). A valid name
/// never leaves the routes directory.
[[nodiscard]] std::optional<std::string> routeNameError(std::string_view name);

}  // namespace divsnav::daemon
