#pragma once

// The daemon's routes on disk: STATE_DIR/routes/NAME.divsroute (DESIGN.md §4, §6).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "divsnav/daemon/route_file.h"
#include "divsnav/nav/route.h"

namespace divsnav::daemon {

/// \brief What `routes list` shows of one stored route.
struct RouteInfo {
  std::string name;
  double length_m = 0.0;
  std::size_t frames = 0;            ///< selected frames (profile entries)
  std::int64_t created_unix_ns = 0;  ///< teach start, UTC
  std::string created_iso;           ///< the same as ISO 8601 UTC, "2026-12-17T21:50:00Z"
  bool complete = false;             ///< false: a teach interrupted after its last checkpoint
  bool damaged = false;              ///< always false in list(): damaged files are problems
};

/// \brief ISO 8601 UTC of \a unix_ns to the second, "2026-12-17T21:50:00Z".
[[nodiscard]] std::string isoUtc(std::int64_t unix_ns);

/// \brief Whether save() may replace an existing route of the same name.
enum class SaveMode {
  kReplace,     ///< replace it (a teach's later checkpoints)
  kCreateOnly,  ///< refuse if the name exists (never overwrite an earlier route)
};

/// \brief The routes directory: list, load, save and delete routes by name.
///
/// Every route is one file NAME.divsroute with NAME `[A-Za-z0-9_-]{1,64}` (routeNameError());
/// other names are refused, so no operation leaves the directory, and a route file that is a
/// symbolic link is refused too. save() writes NAME.divsroute.tmp-XXXXXX, fsyncs it, renames
/// it over NAME.divsroute and fsyncs the directory: at any moment of a crash or power loss the
/// route is either wholly old or wholly new. Damaged files are refused with the decoder's
/// error and never changed or removed.
///
/// The constructor does no I/O; open() creates the directory. All methods do disk I/O and may
/// allocate: not real-time safe. Thread-safe: the object holds only the directory's path, and
/// every change on disk is a single rename or unlink, so a load() concurrent with a save() of
/// the same name reads the old or the new route, never a mixture.
class RouteStore {
 public:
  /// \brief Suffix of route files.
  static constexpr std::string_view kSuffix = ".divsroute";

  explicit RouteStore(std::filesystem::path routes_dir);

  /// \brief Creates the routes directory (and missing parents), mode 0750, when missing, and
  /// checks that it is a directory this process can write.
  /// \return an error sentence, or std::nullopt.
  [[nodiscard]] std::optional<std::string> open();

  /// \brief Removes the temporary files (NAME.divsroute.tmp-*) an interrupted save() left.
  /// Call it at start-up, before any save(): it would remove the temporary of one under way.
  /// \return how many were removed.
  std::size_t removeLeftovers();

  /// \brief The loadable routes, sorted by name. A file that cannot be loaded (damaged,
  /// truncated, a newer format, a symbolic link, a bad name) is not listed; each gets one line
  /// "FILE: reason" in \a problems (when given) and is left in place. Temporary files are
  /// ignored.
  [[nodiscard]] std::vector<RouteInfo> list(std::vector<std::string>* problems = nullptr) const;

  /// \brief The route named \a name_or_latest, or with "latest" the most recently created
  /// loadable one (complete or not; the name decides between equal creation times).
  /// \param[out] error when refused: one sentence (no such route, bad name, damaged file …).
  [[nodiscard]] std::optional<LoadedRoute> load(std::string_view name_or_latest,
                                                std::string* error) const;

  /// \brief The RouteInfo of route \a name (decodes the whole file, as load()).
  [[nodiscard]] std::optional<RouteInfo> info(std::string_view name, std::string* error) const;

  /// \brief Deletes route \a name (and fsyncs the directory). A damaged file may be deleted; a
  /// symbolic link is refused. \return false with \a error (one sentence) when refused.
  [[nodiscard]] bool remove(std::string_view name, std::string* error);

  /// \brief Writes \a route with \a meta as route \a name, atomically and durably (see the
  /// class). Refused: a bad name, a route routeEncodeError() refuses, an existing name with
  /// SaveMode::kCreateOnly. The image is decoded once before it is written.
  /// \return an error sentence, or std::nullopt.
  [[nodiscard]] std::optional<std::string> save(std::string_view name, const nav::Route& route,
                                                const RouteMeta& meta,
                                                SaveMode mode = SaveMode::kReplace);

  /// \brief True when a file (of any kind) named NAME.divsroute exists.
  [[nodiscard]] bool exists(std::string_view name) const;

  /// \brief The file of route \a name (which must pass routeNameError()).
  [[nodiscard]] std::filesystem::path pathOf(std::string_view name) const;
  [[nodiscard]] const std::filesystem::path& directory() const { return dir_; }

 private:
  /// Reads and decodes the file of \a name (a valid name).
  std::optional<LoadedRoute> read(std::string_view name, std::string* error) const;

  std::filesystem::path dir_;
};

/// \brief The recorder thread's teach writer: collects a route frame by frame and saves it to
/// the store every N metres (checkpoints, marked incomplete) and when the teach ends
/// (marked complete).
///
/// States: idle →begin()→ teaching →finish()/abandon()→ idle. begin() refuses a name that
/// exists (never overwrites an earlier route) and reserves the route for the constructor's
/// max_frames; add() appends without allocating; checkpoint() and finish() write the whole
/// route so far with RouteStore::save() (the first write with SaveMode::kCreateOnly). A
/// SIGKILL or power loss at any moment leaves the route loadable up to its last checkpoint
/// (listed complete = false), or absent before the first one; earlier routes are never
/// touched. A route with no frames is never written.
///
/// Not thread-safe: one thread (the recorder) calls it. Not real-time safe but add(), which
/// is after begin().
class RouteCheckpointWriter {
 public:
  /// \param store where routes go (must outlive the writer).
  /// \param max_frames capacity of one taught route, selected frames.
  /// \param checkpoint_interval_m distance between checkpoints, metres (> 0; default 1 m).
  RouteCheckpointWriter(RouteStore& store, std::size_t max_frames,
                        double checkpoint_interval_m = 1.0);
  RouteCheckpointWriter(const RouteCheckpointWriter&) = delete;
  RouteCheckpointWriter& operator=(const RouteCheckpointWriter&) = delete;
  ~RouteCheckpointWriter() = default;
  RouteCheckpointWriter(RouteCheckpointWriter&&) = delete;
  RouteCheckpointWriter& operator=(RouteCheckpointWriter&&) = delete;

  /// \brief Starts route \a name taught with \a params and \a meta (meta.created_unix_ns 0:
  /// now, from the realtime clock; meta.complete is ignored). Refused: a teach under way, a
  /// bad name, an existing route of that name, parameters the store cannot write (d or g
  /// beyond nav::kMaxRecordBins / kMaxRecordGroundBins, invalid values, a camera size other
  /// than \a params' ). \return an error sentence, or std::nullopt.
  [[nodiscard]] std::optional<std::string> begin(std::string_view name,
                                                 const nav::RouteParams& params,
                                                 const RouteMeta& meta);

  /// \brief Appends one selected frame (as nav::Route::append()). \return false when not
  /// teaching, when the route is full (max_frames), or the record does not fit the route.
  /// No allocation.
  [[nodiscard]] bool add(const nav::RouteFrameRecord& frame);
  /// \brief The teach's start view (RouteMeta::start_view), saved with every checkpoint from
  /// now on.
  void setStartView(const nav::StartView& view) { meta_.start_view = view; }

  /// \brief True when teaching, frames were added since the last save, and \a distance_m (the
  /// travelled distance on the route's scale, as RouteFrameRecord::distance_m) is at least
  /// the checkpoint interval past the last checkpoint.
  [[nodiscard]] bool checkpointDue(double distance_m) const;
  /// \brief checkpointDue() at the last added frame's distance.
  [[nodiscard]] bool checkpointDue() const;

  /// \brief Saves the route so far, marked incomplete. Nothing to do (std::nullopt) without
  /// new frames. \return an error sentence (the teach goes on; the last good checkpoint
  /// stays on disk), or std::nullopt.
  [[nodiscard]] std::optional<std::string> checkpoint();

  /// \brief Saves the route, marked complete, and ends the teach. A route without frames is
  /// not saved (an error says so) and the teach ends. On a failed save the teach stays under
  /// way, so finish() can be tried again (or abandon()).
  /// \return an error sentence, or std::nullopt.
  [[nodiscard]] std::optional<std::string> finish();

  /// \brief Ends the teach without saving again: its last checkpoint, if any, stays on disk
  /// (incomplete). No-op when idle.
  void abandon();

  [[nodiscard]] bool teaching() const { return teaching_; }
  /// \brief Name of the route being taught ("" when idle).
  [[nodiscard]] const std::string& name() const { return name_; }
  /// \brief The route so far.
  [[nodiscard]] const nav::Route& route() const { return route_; }
  /// \brief Frames in the last saved checkpoint (0: none yet).
  [[nodiscard]] std::size_t savedFrames() const { return saved_frames_; }
  /// \brief Distance of the last saved checkpoint, metres (0: none yet).
  [[nodiscard]] double savedDistance_m() const { return saved_distance_m_; }

 private:
  std::optional<std::string> save(bool complete);

  RouteStore& store_;
  std::size_t max_frames_;
  double interval_m_;
  bool teaching_ = false;
  std::string name_;
  RouteMeta meta_;
  nav::Route route_;
  std::size_t saved_frames_ = 0;
  double saved_distance_m_ = 0.0;
  bool created_ = false;  // the route's file exists (later saves replace it)
};

}  // namespace divsnav::daemon
