#include "divsnav/daemon/daemon_paths.h"

#include <cstdlib>

namespace divsnav::daemon {

namespace {

constexpr std::size_t kMaxRouteNameLength = 64;

std::filesystem::path pick(const std::string& option, const char* variable, const char* fallback,
                           EnvironmentLookup environment) {
  if (!option.empty()) {
    return option;
  }
  const char* value = environment(variable);
  if (value != nullptr && *value != '\0') {
    // systemd passes one path per configured directory, separated by ':'; the first is ours.
    const std::string_view list(value);
    const std::string_view first = list.substr(0, list.find(':'));
    if (!first.empty()) {
      return {std::string(first)};
    }
  }
  return fallback;
}

bool allowed(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
         c == '_';
}

}  // namespace

std::filesystem::path DaemonPaths::routeFile(std::string_view name) const {
  return routesDir() / (std::string(name) + ".divsroute");
}

DaemonPaths resolvePaths(const PathOptions& options, EnvironmentLookup environment) {
  if (environment == nullptr) {
    environment = [](const char* name) -> const char* { return std::getenv(name); };
  }
  DaemonPaths paths;
  paths.state_dir = pick(options.state_dir, "STATE_DIRECTORY", "/var/lib/divsd", environment);
  paths.runtime_dir = pick(options.runtime_dir, "RUNTIME_DIRECTORY", "/run/divsd", environment);
  paths.logs_dir = pick(options.logs_dir, "LOGS_DIRECTORY", "/var/log/divsd", environment);
  return paths;
}

std::optional<std::string> routeNameError(std::string_view name) {
  if (name.empty()) {
    return "a route name cannot be empty";
  }
  if (name.size() > kMaxRouteNameLength) {
    return "a route name has at most 64 characters";
  }
  if (name == "latest") {
    return "\"latest\" is not a route name: it means the newest route";
  }
  for (const char c : name) {
    if (!allowed(c)) {
      return "a route name has only letters, digits, '-' and '_'";
    }
  }
  return std::nullopt;
}

}  // namespace divsnav::daemon
