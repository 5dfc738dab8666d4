#include "divsnav/daemon/route_store.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <system_error>
#include <utility>

#include "divsnav/daemon/daemon_paths.h"

namespace divsnav::daemon {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kTemporaryMarker = ".divsroute.tmp-";
constexpr mode_t kDirectoryMode = 0750;
constexpr mode_t kFileMode = 0640;

/// The system's reason for \a error_number (thread-safe GNU strerror_r).
std::string reason(int error_number) {
  char buffer[256];
  return ::strerror_r(error_number, buffer, sizeof buffer);
}

std::string inQuotes(std::string_view name) {
  std::string out = "'";
  out += name;
  out += '\'';
  return out;
}

/// Closes \a fd on scope exit.
class FdGuard {
 public:
  explicit FdGuard(int fd) : fd_(fd) {}
  ~FdGuard() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  FdGuard(const FdGuard&) = delete;
  FdGuard& operator=(const FdGuard&) = delete;
  FdGuard(FdGuard&&) = delete;
  FdGuard& operator=(FdGuard&&) = delete;
  [[nodiscard]] int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

std::optional<std::string> fsyncDirectory(const fs::path& dir) {
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): open(2) is variadic for its mode.
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    return "opening " + dir.string() + " to fsync it: " + reason(errno);
  }
  const int synced = ::fsync(fd);
  const int e = errno;
  ::close(fd);
  if (synced != 0) {
    return "the fsync of " + dir.string() + ": " + reason(e);
  }
  return std::nullopt;
}

bool writeAll(int fd, std::span<const std::uint8_t> data, int& error_number) {
  while (!data.empty()) {
    const ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      error_number = errno;
      return false;
    }
    data = data.subspan(static_cast<std::size_t>(n));
  }
  return true;
}

/// Renames \a from to \a to unless \a to exists (atomically: renameat2 RENAME_NOREPLACE, or a
/// hard link where the file system lacks it). 0 or an errno (EEXIST when \a to exists).
int renameNoReplace(const fs::path& from, const fs::path& to) {
#ifdef RENAME_NOREPLACE
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0) {
    return 0;
  }
  if (errno != EINVAL && errno != ENOSYS) {
    return errno;
  }
#endif
  if (::link(from.c_str(), to.c_str()) != 0) {
    return errno;
  }
  ::unlink(from.c_str());
  return 0;
}

std::int64_t realtimeNowNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

RouteInfo infoOf(std::string_view name, const LoadedRoute& loaded) {
  RouteInfo info;
  info.name = std::string(name);
  info.length_m = loaded.route.length_m();
  info.frames = loaded.route.profileSize();
  info.created_unix_ns = loaded.meta.created_unix_ns;
  info.created_iso = isoUtc(loaded.meta.created_unix_ns);
  info.complete = loaded.meta.complete;
  return info;
}

}  // namespace

std::string isoUtc(std::int64_t unix_ns) {
  std::int64_t seconds = unix_ns / 1'000'000'000;
  if (unix_ns % 1'000'000'000 < 0) {
    --seconds;  // floor, for times before 1970
  }
  const auto t = static_cast<std::time_t>(seconds);
  std::tm tm{};
  if (::gmtime_r(&t, &tm) == nullptr) {
    return "?";
  }
  char buffer[32];
  const std::size_t n = std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return {buffer, n};
}

RouteStore::RouteStore(fs::path routes_dir) : dir_(std::move(routes_dir)) {}

fs::path RouteStore::pathOf(std::string_view name) const {
  std::string file(name);
  file += kSuffix;
  return dir_ / file;
}

std::optional<std::string> RouteStore::open() {
  if (dir_.empty()) {
    return "the routes directory is not set";
  }
  // Create the missing directories from the outermost one in.
  std::vector<fs::path> missing;
  for (fs::path p = dir_; !p.empty(); p = p.parent_path()) {
    struct stat st {};
    if (::stat(p.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode)) {
        return "cannot use the routes directory " + dir_.string() + ": " + p.string() +
               " is not a directory";
      }
      break;
    }
    if (errno != ENOENT && errno != ENOTDIR) {  // ENOTDIR: a parent is a file, found next
      return "cannot use the routes directory " + dir_.string() + ": " + p.string() + ": " +
             reason(errno);
    }
    missing.push_back(p);
    if (p == p.parent_path()) {
      break;
    }
  }
  for (std::size_t i = missing.size(); i-- > 0;) {  // outermost first
    const fs::path& dir = missing[i];
    if (::mkdir(dir.c_str(), kDirectoryMode) != 0 && errno != EEXIST) {
      return "cannot create the routes directory " + dir.string() + ": " + reason(errno);
    }
  }
  if (!missing.empty() && ::chmod(dir_.c_str(), kDirectoryMode) != 0) {
    return "cannot set the mode of the routes directory " + dir_.string() + ": " + reason(errno);
  }
  if (::access(dir_.c_str(), R_OK | W_OK | X_OK) != 0) {
    return "cannot write the routes directory " + dir_.string() + ": " + reason(errno);
  }
  return std::nullopt;
}

std::size_t RouteStore::removeLeftovers() {
  std::size_t removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string file = it->path().filename().string();
    if (file.find(kTemporaryMarker) != std::string::npos && ::unlink(it->path().c_str()) == 0) {
      ++removed;
    }
  }
  if (removed > 0) {
    (void)fsyncDirectory(dir_);
  }
  return removed;
}

bool RouteStore::exists(std::string_view name) const {
  struct stat st {};
  return !routeNameError(name) && ::lstat(pathOf(name).c_str(), &st) == 0;
}

std::optional<LoadedRoute> RouteStore::read(std::string_view name, std::string* error) const {
  const fs::path path = pathOf(name);
  const auto fail = [&](const std::string& why) -> std::optional<LoadedRoute> {
    if (error != nullptr) {
      *error = "route " + inQuotes(name) + " (" + path.string() + ") cannot be loaded: " + why;
    }
    return std::nullopt;
  };
  // O_NOFOLLOW: a symbolic link is refused, whatever it points at; O_NONBLOCK: a FIFO planted
  // under a route's name does not hang the reader (fstat refuses it next).
  int fd = -1;
  do {
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): open(2) is variadic for its mode.
    fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    if (errno == ENOENT) {
      if (error != nullptr) {
        *error = "no route named " + inQuotes(name);
      }
      return std::nullopt;
    }
    return fail(errno == ELOOP ? std::string("it is a symbolic link, not a route file")
                               : reason(errno));
  }
  FdGuard guard(fd);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    return fail(reason(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    return fail("it is not a regular file");
  }
  if (static_cast<std::uint64_t>(st.st_size) > kMaxRouteFileBytes) {
    return fail("it is larger than " + std::to_string(kMaxRouteFileBytes >> 20) + " MiB");
  }
  std::vector<std::uint8_t> image(static_cast<std::size_t>(st.st_size));
  std::size_t done = 0;
  while (done < image.size()) {
    const ssize_t n = ::read(fd, image.data() + done, image.size() - done);
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      return fail(reason(errno));
    }
    if (n == 0) {
      image.resize(done);  // shrank while read: decoding refuses what is left
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  std::string why;
  auto loaded = decodeRoute(image, &why);
  if (!loaded) {
    return fail(why);
  }
  return loaded;
}

std::vector<RouteInfo> RouteStore::list(std::vector<std::string>* problems) const {
  std::vector<RouteInfo> routes;
  std::error_code ec;
  fs::directory_iterator it(dir_, ec);
  if (ec) {
    if (problems != nullptr) {
      problems->push_back(dir_.string() + ": cannot list the routes directory: " + ec.message());
    }
    return routes;
  }
  for (fs::directory_iterator end; !ec && it != end; it.increment(ec)) {
    const std::string file = it->path().filename().string();
    if (file.size() <= kSuffix.size() ||
        file.compare(file.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0) {
      continue;  // not a route file (temporary files end in .tmp-XXXXXX)
    }
    const std::string name = file.substr(0, file.size() - kSuffix.size());
    if (auto bad = routeNameError(name)) {
      if (problems != nullptr) {
        problems->push_back(it->path().string() + ": not a route: " + *bad);
      }
      continue;
    }
    std::string error;
    if (auto loaded = read(name, &error)) {
      routes.push_back(infoOf(name, *loaded));
    } else if (problems != nullptr) {
      problems->push_back(error);
    }
  }
  if (ec && problems != nullptr) {
    problems->push_back(dir_.string() + ": listing stopped: " + ec.message());
  }
  std::sort(routes.begin(), routes.end(),
            [](const RouteInfo& a, const RouteInfo& b) { return a.name < b.name; });
  return routes;
}

std::optional<LoadedRoute> RouteStore::load(std::string_view name_or_latest,
                                            std::string* error) const {
  if (name_or_latest == "latest") {
    std::vector<std::string> problems;
    const std::vector<RouteInfo> routes = list(&problems);
    if (routes.empty()) {
      if (error != nullptr) {
        *error = problems.empty()
                     ? std::string("no route is stored")
                     : "no loadable route is stored (" + std::to_string(problems.size()) +
                           " damaged or foreign files: see routes list)";
      }
      return std::nullopt;
    }
    const auto newest =
        std::max_element(routes.begin(), routes.end(), [](const RouteInfo& a, const RouteInfo& b) {
          return a.created_unix_ns != b.created_unix_ns ? a.created_unix_ns < b.created_unix_ns
                                                        : a.name < b.name;
        });
    return read(newest->name, error);
  }
  if (auto bad = routeNameError(name_or_latest)) {
    if (error != nullptr) {
      *error = *bad;
    }
    return std::nullopt;
  }
  return read(name_or_latest, error);
}

std::optional<RouteInfo> RouteStore::info(std::string_view name, std::string* error) const {
  if (auto bad = routeNameError(name)) {
    if (error != nullptr) {
      *error = *bad;
    }
    return std::nullopt;
  }
  auto loaded = read(name, error);
  if (!loaded) {
    return std::nullopt;
  }
  return infoOf(name, *loaded);
}

bool RouteStore::remove(std::string_view name, std::string* error) {
  const auto fail = [error](std::string why) {
    if (error != nullptr) {
      *error = std::move(why);
    }
    return false;
  };
  if (auto bad = routeNameError(name)) {
    return fail(*bad);
  }
  const fs::path path = pathOf(name);
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    return fail(errno == ENOENT ? "no route named " + inQuotes(name)
                                : "cannot delete route " + inQuotes(name) + ": " + reason(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    return fail("cannot delete route " + inQuotes(name) + ": " + path.string() +
                (S_ISLNK(st.st_mode) ? " is a symbolic link" : " is not a regular file") +
                ", not a route file");
  }
  if (::unlink(path.c_str()) != 0) {
    return fail("cannot delete route " + inQuotes(name) + ": " + reason(errno));
  }
  if (auto problem = fsyncDirectory(dir_)) {
    return fail("route " + inQuotes(name) + " deleted, but " + *problem);
  }
  return true;
}

std::optional<std::string> RouteStore::save(std::string_view name, const nav::Route& route,
                                            const RouteMeta& meta, SaveMode mode) {
  if (auto bad = routeNameError(name)) {
    return *bad;
  }
  const fs::path path = pathOf(name);
  const std::string what = "cannot save route " + inQuotes(name) + " to " + path.string() + ": ";
  std::vector<std::uint8_t> image;
  if (auto problem = routeEncodeError(route, meta, &image)) {
    return what + *problem;
  }
  struct stat st {};
  if (mode == SaveMode::kCreateOnly && ::lstat(path.c_str(), &st) == 0) {
    return what + "a route of that name exists";
  }
  std::string temporary = path.string();
  temporary += ".tmp-XXXXXX";
  const int fd = ::mkostemp(temporary.data(), O_CLOEXEC);
  if (fd < 0) {
    return what + "creating a temporary file: " + reason(errno);
  }
  FdGuard guard(fd);
  const auto discard = [&](const std::string& why) {
    ::close(guard.release());
    ::unlink(temporary.c_str());
    return what + why;
  };
  int e = 0;
  if (::fchmod(fd, kFileMode) != 0) {
    return discard("setting the temporary file's mode: " + reason(errno));
  }
  if (!writeAll(fd, image, e)) {
    return discard("writing " + temporary + ": " + reason(e));
  }
  // The data must be on disk before the rename makes it visible under the route's name.
  if (::fsync(fd) != 0) {
    return discard("the fsync of " + temporary + ": " + reason(errno));
  }
  if (::close(guard.release()) != 0 && errno != EINTR) {
    e = errno;
    ::unlink(temporary.c_str());
    return what + "closing " + temporary + ": " + reason(e);
  }
  if (mode == SaveMode::kCreateOnly) {
    e = renameNoReplace(temporary, path);
  } else {
    e = ::rename(temporary.c_str(), path.c_str()) == 0 ? 0 : errno;
  }
  if (e != 0) {
    ::unlink(temporary.c_str());
    return what + (e == EEXIST ? std::string("a route of that name exists") : reason(e));
  }
  // The rename itself is durable only once the directory is.
  if (auto problem = fsyncDirectory(dir_)) {
    return "route " + inQuotes(name) + " written, but " + *problem +
           " (it may not survive a power loss)";
  }
  return std::nullopt;
}

// ---- RouteCheckpointWriter -----------------------------------------------------------------

RouteCheckpointWriter::RouteCheckpointWriter(RouteStore& store, std::size_t max_frames,
                                             double checkpoint_interval_m)
    : store_(store), max_frames_(max_frames), interval_m_(checkpoint_interval_m) {}

std::optional<std::string> RouteCheckpointWriter::begin(std::string_view name,
                                                        const nav::RouteParams& params,
                                                        const RouteMeta& meta) {
  if (teaching_) {
    return "a teach is under way (route " + inQuotes(name_) + ")";
  }
  if (auto bad = routeNameError(name)) {
    return bad;
  }
  if (store_.exists(name)) {
    return "a route named " + inQuotes(name) + " exists; delete it or choose another name";
  }
  if (max_frames_ == 0) {
    return "the route capacity is zero frames";
  }
  if (params.divs.bins > nav::kMaxRecordBins || params.ground.bins > nav::kMaxRecordGroundBins) {
    return "d = " + std::to_string(params.divs.bins) +
           ", g = " + std::to_string(params.ground.bins) +
           ": divsd stores routes of d <= " + std::to_string(nav::kMaxRecordBins) +
           " and g <= " + std::to_string(nav::kMaxRecordGroundBins);
  }
  RouteMeta m = meta;
  m.complete = false;
  if (m.created_unix_ns == 0) {
    m.created_unix_ns = realtimeNowNs();
  }
  // Everything a checkpoint would refuse, checked now on a one-frame route.
  {
    nav::Route probe;
    probe.reserve(1, params.divs.bins, params.ground.bins);
    probe.setParams(params);
    (void)probe.appendProfile(0.0, 0.0, {}, {});
    if (auto problem = routeEncodeError(probe, m)) {
      return "cannot teach route " + inQuotes(name) + ": " + *problem;
    }
  }
  route_.reserve(max_frames_, params.divs.bins, params.ground.bins);
  route_.setParams(params);
  name_ = std::string(name);
  meta_ = m;
  saved_frames_ = 0;
  saved_distance_m_ = 0.0;
  created_ = false;
  teaching_ = true;
  return std::nullopt;
}

bool RouteCheckpointWriter::add(const nav::RouteFrameRecord& frame) {
  return teaching_ && route_.append(frame);
}

bool RouteCheckpointWriter::checkpointDue(double distance_m) const {
  return teaching_ && route_.profileSize() > saved_frames_ &&
         distance_m - saved_distance_m_ >= interval_m_;
}

bool RouteCheckpointWriter::checkpointDue() const {
  return checkpointDue(route_.length_m());
}

std::optional<std::string> RouteCheckpointWriter::save(bool complete) {
  meta_.complete = complete;
  auto error =
      store_.save(name_, route_, meta_, created_ ? SaveMode::kReplace : SaveMode::kCreateOnly);
  if (!created_) {
    // begin() saw no file of this name and only this writer writes it: a file there now is
    // this route (e.g. renamed, but the directory's fsync failed).
    created_ = !error || store_.exists(name_);
  }
  if (!error) {
    saved_frames_ = route_.profileSize();
    saved_distance_m_ = route_.length_m();
  }
  return error;
}

std::optional<std::string> RouteCheckpointWriter::checkpoint() {
  if (!teaching_) {
    return std::string("no teach is under way");
  }
  if (route_.profileSize() == saved_frames_) {
    return std::nullopt;
  }
  return save(false);
}

std::optional<std::string> RouteCheckpointWriter::finish() {
  if (!teaching_) {
    return std::string("no teach is under way");
  }
  if (route_.empty()) {
    abandon();
    return std::string("the teach recorded no frames; nothing was saved");
  }
  auto error = save(true);
  if (!error) {
    teaching_ = false;
    name_.clear();
  }
  return error;
}

void RouteCheckpointWriter::abandon() {
  teaching_ = false;
  name_.clear();
}

}  // namespace divsnav::daemon
