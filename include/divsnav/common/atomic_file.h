#pragma once

// Files that are either wholly old or wholly new (DESIGN.md §6: "write, fsync, rename"): a
// crash or power loss at any moment never leaves a half-written target.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace divsnav::common {

/// \brief Replaces \a path with \a data atomically and durably: writes a temporary file in the
/// same directory, fsyncs it, renames it over \a path and fsyncs the directory. On a failure
/// before the rename \a path is left as it was (old content, or absent) and the temporary file
/// is removed; only the last step, the directory's fsync, can fail with the new content in place
/// (the error says so: it may not survive a power loss).
///
/// The new file gets mode 0666 minus the umask, like any newly created file. Not real-time
/// safe (disk I/O, allocation); call it from the thread that does the I/O.
/// \return an error, one sentence naming the path and the system's reason; nullopt on success.
[[nodiscard]] std::optional<std::string> writeFileAtomically(const std::filesystem::path& path,
                                                             std::span<const std::byte> data);

/// \brief writeFileAtomically() for text.
[[nodiscard]] std::optional<std::string> writeFileAtomically(const std::filesystem::path& path,
                                                             std::string_view text);

/// \brief A file written piece by piece that replaces its target only on commit().
///
/// States: closed → open() → open (append() any number of times) → commit() → closed, the
/// target replaced. Destroying an open writer, or a failed append() or commit(), discards the
/// temporary file and leaves the target untouched; a failed writer is closed. Move-only.
/// Not real-time safe (disk I/O).
class AtomicFileWriter {
 public:
  AtomicFileWriter() = default;
  ~AtomicFileWriter();
  AtomicFileWriter(AtomicFileWriter&& other) noexcept;
  AtomicFileWriter& operator=(AtomicFileWriter&& other) noexcept;
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  /// \brief Creates the temporary file next to \a path (discarding any earlier open one).
  /// \return an error (one sentence with the path and the reason); nullopt on success.
  [[nodiscard]] std::optional<std::string> open(const std::filesystem::path& path);

  /// \brief Appends \a data to the temporary file. Requires isOpen().
  /// \return an error (the writer is then closed, the target untouched); nullopt on success.
  [[nodiscard]] std::optional<std::string> append(std::span<const std::byte> data);
  /// \brief append() for text.
  [[nodiscard]] std::optional<std::string> append(std::string_view text);

  /// \brief fsyncs the temporary file, renames it over the target and fsyncs the directory.
  /// Requires isOpen(); the writer is closed afterwards, whatever the outcome.
  /// \return an error (the target is then as it was before open(), but for a failed fsync of
  /// the directory, see writeFileAtomically()); nullopt on success.
  [[nodiscard]] std::optional<std::string> commit();

  /// \brief Discards the temporary file; the target is untouched. No-op when closed.
  void discard() noexcept;

  /// \brief True between a successful open() and commit() / discard() / a failure.
  [[nodiscard]] bool isOpen() const { return fd_ >= 0; }
  /// \brief The file commit() replaces.
  [[nodiscard]] const std::filesystem::path& target() const { return target_; }

 private:
  /// Closes and removes the temporary file, then returns \a error.
  std::optional<std::string> fail(std::string error);

  int fd_ = -1;
  std::filesystem::path target_;
  std::filesystem::path temporary_;
};

}  // namespace divsnav::common
