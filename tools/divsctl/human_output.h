#pragma once

// divsctl's readable summaries of the daemon's results (without --json). Tolerant: a key that
// is missing or of another type prints as "?" (or is left out), never fails, so an older
// divsctl still reads a newer daemon.

#include <nlohmann/json.hpp>
#include <string>

namespace divsnav::divsctl {

/// \brief `status`: mode, route and progress, estimate, faults, last fault, loop figures and,
/// under --sim, the ground truth. One item a line, ends with '\n'.
[[nodiscard]] std::string formatStatus(const nlohmann::json& status);

/// \brief `routes list`: a table NAME LENGTH_M FRAMES CREATED COMPLETE, or "no routes".
[[nodiscard]] std::string formatRouteList(const nlohmann::json& routes);

/// \brief `routes show` and any other object: "key: value" a line (nested values as compact
/// JSON); a non-object prints as compact JSON.
[[nodiscard]] std::string formatObject(const nlohmann::json& value);

/// \brief Commands that change something: the result's "message" string, if any, else nothing.
[[nodiscard]] std::string formatAction(const nlohmann::json& result);

}  // namespace divsnav::divsctl
