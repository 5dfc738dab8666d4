// divs-eval — offline evaluation of the DiVS method on sequence folders (DESIGN.md §4).
//
//   divs-eval vectors SEQ --csv OUT            one change vector per selected frame
//   divs-eval shift TEACH REPLAY --csv OUT     one shift estimate per replay frame
//   divs-eval synth OUT --shift-columns K      a synthetic corridor teach/replay pair
//
// Bad input (missing folder, unreadable image, mismatched sizes, bad odometry, bad option) is
// one line on stderr and exit status 2. Outputs are written to a temporary file, fsynced and
// renamed into place (common::AtomicFileWriter), so a failed run or a crash never leaves a
// half-written or clobbered CSV.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <ostream>
#include <streambuf>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "divsnav/common/atomic_file.h"
#include "divsnav/common/sequence_folder.h"
#include "divsnav/core/divs_stream.h"
#include "divsnav/core/drift_estimator.h"
#include "divsnav/core/frame_selector.h"
#include "divsnav/core/params.h"
#include "synthetic_corridor.h"

namespace {

namespace fs = std::filesystem;
using divsnav::core::DivsParams;

constexpr int kBadInput = 2;

/// One clear line, exit 2: the whole error policy of the tool.
struct Failure {
  std::string message;
};

[[noreturn]] void fail(const std::string& message) {
  throw Failure{message};
}

/// printf's %.*f (%+.*f when \a plus): std::to_chars with a precision is specified to equal it.
std::string fixed(double value, int decimals, bool plus = false) {
  std::array<char, 400> buffer{};
  const std::to_chars_result written = std::to_chars(buffer.data(), buffer.data() + buffer.size(),
                                                     value, std::chars_format::fixed, decimals);
  std::string text(buffer.data(), written.ec == std::errc{} ? written.ptr : buffer.data());
  return plus && !std::signbit(value) ? "+" + text : text;
}

/// printf's %+d.
std::string signedInt(int value) {
  return value >= 0 ? "+" + std::to_string(value) : std::to_string(value);
}

/// An output file that appears only when complete (DESIGN.md §6: write, fsync, rename, fsync
/// the directory, by common::AtomicFileWriter). Written through out(), a std::ostream whose
/// buffer goes to the writer's temporary file 64 KiB at a time; a run that fails before
/// commit() removes the temporary file and leaves the target as it was.
class AtomicCsv {
 public:
  explicit AtomicCsv(const fs::path& path) : buffer_(writer_), out_(&buffer_) {
    if (auto error = writer_.open(path)) {
      fail(*error);
    }
    out_.precision(9);
  }
  AtomicCsv(const AtomicCsv&) = delete;
  AtomicCsv& operator=(const AtomicCsv&) = delete;
  ~AtomicCsv() = default;
  AtomicCsv(AtomicCsv&&) = delete;
  AtomicCsv& operator=(AtomicCsv&&) = delete;
  std::ostream& out() { return out_; }
  void commit() {
    out_.flush();
    if (buffer_.error()) {
      fail(*buffer_.error());
    }
    if (!out_) {
      fail(writer_.target().string() + ": writing the output failed");
    }
    if (auto error = writer_.commit()) {
      fail(*error);
    }
  }

 private:
  /// A stream buffer that appends to an AtomicFileWriter; the first failure is kept.
  class WriterBuffer : public std::streambuf {
   public:
    explicit WriterBuffer(divsnav::common::AtomicFileWriter& writer) : writer_(writer) {
      setp(chars_.data(), chars_.data() + chars_.size());
    }
    [[nodiscard]] const std::optional<std::string>& error() const { return error_; }

   protected:
    int_type overflow(int_type ch) override {
      if (!drain()) {
        return traits_type::eof();
      }
      if (!traits_type::eq_int_type(ch, traits_type::eof())) {
        *pptr() = traits_type::to_char_type(ch);
        pbump(1);
      }
      return traits_type::not_eof(ch);
    }
    int sync() override { return drain() ? 0 : -1; }

   private:
    bool drain() {
      if (error_) {
        return false;
      }
      if (auto error = writer_.append(
              std::string_view(pbase(), static_cast<std::size_t>(pptr() - pbase())))) {
        error_ = std::move(error);
        return false;
      }
      setp(chars_.data(), chars_.data() + chars_.size());
      return true;
    }

    divsnav::common::AtomicFileWriter& writer_;
    std::array<char, std::size_t{64} * 1024> chars_{};
    std::optional<std::string> error_;
  };

  divsnav::common::AtomicFileWriter writer_;
  WriterBuffer buffer_;
  std::ostream out_;
};

divsnav::core::ImageView viewOf(const cv::Mat& image) {
  return {image.data, image.cols, image.rows, static_cast<std::ptrdiff_t>(image.step)};
}

/// Reports progress on stderr for long sequences (every 10 %).
class Progress {
 public:
  Progress(std::string what, std::size_t total) : what_(std::move(what)), total_(total) {}
  void update(std::size_t done) {
    if (total_ < 200) {
      return;
    }
    const std::size_t tenth = done * 10 / total_;
    if (tenth != last_tenth_) {
      last_tenth_ = tenth;
      std::cerr << "divs-eval: " << what_ << ' ' << done << '/' << total_ << " frames\n";
    }
  }

 private:
  std::string what_;
  std::size_t total_;
  std::size_t last_tenth_ = 0;
};

/// A selected frame of a sequence, with its position since the start of the sequence.
struct SelectedFrame {
  std::size_t file_index;
  cv::Mat image;
  double time_s;
  double distance_m;
};

/// Walks a sequence and calls \a on_selected for every frame the selector takes (every frame
/// when the sequence has no odometry). Checks that all frames have one size.
template <typename OnSelected>
void forEachSelectedFrame(const divsnav::common::SequenceReader& sequence, const DivsParams& params,
                          const std::string& what, OnSelected&& on_selected) {
  divsnav::core::FrameSelector selector(params.selection_distance_m);
  Progress progress(what, sequence.frames().size());
  cv::Size size;
  for (std::size_t i = 0; i < sequence.frames().size(); ++i) {
    progress.update(i + 1);
    std::string error;
    auto image = divsnav::common::readGrayFrame(sequence.frames()[i], &error);
    if (!image) {
      fail(error);
    }
    if (i == 0) {
      size = image->size();
    } else if (image->size() != size) {
      fail(sequence.frames()[i].string() + ": size " + std::to_string(image->cols) + "x" +
           std::to_string(image->rows) + " differs from the sequence's " +
           std::to_string(size.width) + "x" + std::to_string(size.height));
    }
    auto time_s = static_cast<double>(i);
    auto distance_m = static_cast<double>(i);
    if (sequence.hasOdometry()) {
      time_s = sequence.odometry()[i].time_s - sequence.odometry().front().time_s;
      distance_m = sequence.odometry()[i].distance_m - sequence.odometry().front().distance_m;
      if (!selector.offer(distance_m)) {
        continue;
      }
    }
    on_selected(SelectedFrame{i, std::move(*image), time_s, distance_m});
  }
}

divsnav::common::SequenceReader open(const fs::path& folder) {
  std::string error;
  divsnav::common::SequenceReader sequence;
  if (!sequence.open(folder, &error)) {
    fail(error);
  }
  return sequence;
}

void requireOdometry(const divsnav::common::SequenceReader& s, const DivsParams& params) {
  using divsnav::core::CorrespondenceMode;
  if (!s.hasOdometry() && params.correspondence != CorrespondenceMode::kIndex &&
      params.correspondence != CorrespondenceMode::kVisual) {
    fail(s.folder().string() + ": no odometry.csv, which correspondence '" +
         std::string(toString(params.correspondence)) +
         "' needs (use --correspondence index or visual for folders without odometry)");
  }
}

void configureOrFail(divsnav::core::DivsStream& stream, const DivsParams& params,
                     const cv::Mat& first, const fs::path& where) {
  if (auto error = stream.configure(params, first.cols, first.rows)) {
    fail(where.string() + ": " + *error);
  }
}

int runVectors(const fs::path& folder, const fs::path& csv_path, const DivsParams& params) {
  const auto sequence = open(folder);
  AtomicCsv csv(csv_path);
  csv.out() << "frame";
  for (int j = 0; j < params.bins; ++j) {
    csv.out() << ",v" << j;
  }
  csv.out() << '\n';
  divsnav::core::DivsStream stream;
  bool configured = false;
  std::size_t rows = 0;
  forEachSelectedFrame(sequence, params, "vectors", [&](const SelectedFrame& f) {
    if (!configured) {
      configureOrFail(stream, params, f.image, sequence.frames()[f.file_index]);
      configured = true;
    }
    if (stream.push(viewOf(f.image))) {
      csv.out() << sequence.frames()[f.file_index].filename().string();
      for (const float v : stream.changeVector()) {
        csv.out() << ',' << v;
      }
      csv.out() << '\n';
      ++rows;
    }
  });
  csv.commit();
  std::cout << "divs-eval: " << rows << " change vectors from " << sequence.frames().size()
            << " frames written to " << csv_path.string() << '\n';
  return 0;
}

int runShift(const fs::path& teach_folder, const fs::path& replay_folder, const fs::path& csv_path,
             const DivsParams& params) {
  const auto teach = open(teach_folder);
  const auto replay = open(replay_folder);
  requireOdometry(teach, params);
  requireOdometry(replay, params);

  // The teach route: every teach change vector with its position since the teach start.
  std::vector<double> teach_time;
  std::vector<double> teach_distance;
  std::vector<std::uint32_t> teach_selection;  // selection index of each vector's frame
  std::vector<divsnav::core::ChangeValue> teach_vectors;
  std::vector<std::string> teach_names;
  cv::Size teach_size;
  {
    divsnav::core::DivsStream stream;
    bool configured = false;
    std::uint32_t selected = 0;
    forEachSelectedFrame(teach, params, "teach", [&](const SelectedFrame& f) {
      if (!configured) {
        configureOrFail(stream, params, f.image, teach.frames()[f.file_index]);
        teach_size = f.image.size();
        configured = true;
      }
      const std::uint32_t index = selected++;
      if (stream.push(viewOf(f.image))) {
        teach_time.push_back(f.time_s);
        teach_distance.push_back(f.distance_m);
        teach_selection.push_back(index);
        teach_vectors.insert(teach_vectors.end(), stream.changeVector().begin(),
                             stream.changeVector().end());
        teach_names.push_back(teach.frames()[f.file_index].filename().string());
      }
    });
  }
  if (teach_names.empty()) {
    fail(teach_folder.string() + ": too few selected frames for one change vector (w = " +
         std::to_string(params.window_frames) + " needs " +
         std::to_string(params.window_frames + 1) + ")");
  }
  const divsnav::core::TeachRoute route{
      {teach_time, teach_distance, teach_selection}, teach_vectors, params.bins, {}, {}};

  AtomicCsv csv(csv_path);
  csv.out() << "frame,teach_frame,shift,confidence,delta_theta_deg,delta_y_m";
  for (int s = -(params.bins - 1); s <= params.bins - 1; ++s) {
    csv.out() << ",S" << s;
  }
  csv.out() << '\n';

  divsnav::core::DriftEstimator estimator;
  bool configured = false;
  std::size_t selected = 0;
  std::vector<int> shifts;
  std::size_t no_estimates = 0;
  double confidence_sum = 0.0;
  forEachSelectedFrame(replay, params, "replay", [&](const SelectedFrame& f) {
    if (!configured) {
      if (f.image.size() != teach_size) {
        fail(replay.frames()[f.file_index].string() + ": replay frames are " +
             std::to_string(f.image.cols) + "x" + std::to_string(f.image.rows) +
             " but teach frames are " + std::to_string(teach_size.width) + "x" +
             std::to_string(teach_size.height));
      }
      if (auto error = estimator.configure(params, f.image.cols, f.image.rows)) {
        fail(*error);
      }
      configured = true;
    }
    // Eq. 11 pairs the k-th selected frames of the two steps.
    const std::size_t index = selected++;
    const auto result = estimator.step(viewOf(f.image), {index, f.time_s, f.distance_m}, route);
    if (result.status == divsnav::core::DriftStatus::kNoEstimate) {
      // A flat shift vector (a frozen or blank camera): a row without an estimate.
      ++no_estimates;
      csv.out() << replay.frames()[f.file_index].filename().string() << ','
                << teach_names[result.teach_index] << ",,,,";
    } else if (result.valid()) {
      shifts.push_back(result.shift.shift_columns);
      confidence_sum += result.shift.confidence;
      csv.out() << replay.frames()[f.file_index].filename().string() << ','
                << teach_names[result.teach_index] << ',' << result.shift.shift_columns << ','
                << result.shift.confidence << ',' << result.drift.delta_theta_deg << ','
                << result.drift.delta_y_m;
    } else {
      return;
    }
    for (const double s : estimator.shiftVector()) {
      csv.out() << ',' << s;
    }
    csv.out() << '\n';
  });
  csv.commit();
  if (shifts.empty()) {
    if (no_estimates > 0) {
      std::cout << "divs-eval: no estimate: all " << no_estimates << " shift vectors written to "
                << csv_path.string() << " are flat (a frozen or blank camera?)\n";
    } else {
      std::cout << "divs-eval: no estimate (the replay has fewer than w + 1 = "
                << params.window_frames + 1 << " selected frames)\n";
    }
    return 0;
  }
  std::vector<int> sorted = shifts;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                   sorted.end());
  const int median = sorted[sorted.size() / 2];
  const auto drift = divsnav::core::driftFromShift(median, params);
  std::cout << "divs-eval: " << shifts.size() << " estimates written to " << csv_path.string()
            << "; median shift " << signedInt(median) << " columns (delta_theta "
            << fixed(drift.delta_theta_deg, 1, true) << " deg, delta_y "
            << fixed(drift.delta_y_m, 2, true) << " m), mean confidence "
            << fixed(confidence_sum / static_cast<double>(shifts.size()), 2) << "; " << no_estimates
            << " flat (no estimate)\n";
  return 0;
}

int runSynth(const fs::path& out, int shift_columns, int frames, int width, int height, double gain,
             const DivsParams& params) {
  // The replay sees the teach view moved shift_columns change-vector columns to the right
  // (what a robot turned to the left of the teach path sees), under a lighting gain.
  const double column_px = static_cast<double>(width) / params.bins;
  const int shift_px = static_cast<int>(std::lround(shift_columns * column_px));
  const int margin = std::abs(shift_px);
  const int wide = width + 2 * margin;
  const double f = 0.5 * width / std::tan(M_PI / 6.0);  // 60° across the output width
  const double wide_hfov_deg = 360.0 / M_PI * std::atan(0.5 * wide / f);
  const divsnav::eval::CorridorScene scene(2024);
  divsnav::common::SequenceWriter teach;
  divsnav::common::SequenceWriter replay;
  std::string error;
  if (!teach.open(out / "teach", &error) || !replay.open(out / "replay", &error)) {
    fail(error);
  }
  const double spacing_m = params.selection_distance_m * 1.05;  // every frame gets selected
  for (int k = 0; k < frames; ++k) {
    const double x = spacing_m * k;
    const cv::Mat view = scene.render(x, 0.0, 0.0, wide, height, wide_hfov_deg);
    const divsnav::common::OdometryRow odometry{"", 0.05 * k, x, x, 0.0, 0.0};
    cv::Mat replay_frame;
    view(cv::Rect(margin - shift_px, 0, width, height)).convertTo(replay_frame, CV_8U, gain);
    if (!teach.write(view(cv::Rect(margin, 0, width, height)).clone(), odometry, &error) ||
        !replay.write(replay_frame, odometry, &error)) {
      fail(error);
    }
  }
  if (!teach.close(&error) || !replay.close(&error)) {
    fail(error);
  }
  std::cout << "divs-eval: wrote " << frames << " teach and " << frames << " replay frames ("
            << width << 'x' << height << ", replay shifted " << signedInt(shift_columns)
            << " columns = " << signedInt(shift_px) << " px, gain " << fixed(gain, 2) << ") to "
            << out.string() << '\n';
  return 0;
}

int run(int argc, char** argv) {
  CLI::App app{"divs-eval: offline DiVS evaluation on sequence folders"};
  app.require_subcommand(1);
  DivsParams params;
  std::string otsu_region{toString(params.otsu_region)};
  std::string selection{toString(params.selection)};
  std::string correspondence{toString(params.correspondence)};
  auto add_method_options = [&](CLI::App* sub) {
    sub->add_option("--w", params.window_frames, "binary images per change image (eq. 6)");
    sub->add_option("--d", params.bins, "change vector bins (eq. 8)");
    sub->add_option("--e", params.correlation_window, "WINC window length (eq. 9)");
    sub->add_option("--q", params.selection_distance_m, "selection distance, m (eq. 14)");
    sub->add_option("--downscale", params.downscale, "integer downscale before differencing");
    sub->add_option("--otsu-region", otsu_region, "full | upper");
    sub->add_option("--selection", selection, "hill_climb | argmax");
    sub->add_option("--correspondence", correspondence, "distance | time | index | visual");
    sub->add_option("--visual-window", params.visual_window_vectors,
                    "teach vectors searched ahead by visual correspondence");
  };

  std::string seq;
  std::string teach;
  std::string replay;
  std::string csv;
  auto* vectors = app.add_subcommand("vectors", "write one change vector per selected frame");
  vectors->add_option("SEQ", seq, "sequence folder")->required();
  vectors->add_option("--csv", csv, "output CSV")->required();
  add_method_options(vectors);
  auto* shift = app.add_subcommand("shift", "estimate the shift of a replay against a teach");
  shift->add_option("TEACH", teach, "teach sequence folder")->required();
  shift->add_option("REPLAY", replay, "replay sequence folder")->required();
  shift->add_option("--csv", csv, "output CSV")->required();
  add_method_options(shift);
  std::string synth_out;
  int shift_columns = 0;
  int frames = 60;
  int width = 640;
  int height = 480;
  double gain = 1.0;
  auto* synth = app.add_subcommand("synth", "write a synthetic corridor teach/replay pair");
  synth->add_option("OUT", synth_out, "output folder (gets teach/ and replay/)")->required();
  synth->add_option("--shift-columns", shift_columns, "replay shift, change-vector columns")
      ->check(CLI::Range(-20, 20));
  synth->add_option("--frames", frames, "frames per sequence")->check(CLI::Range(2, 100000));
  synth->add_option("--width", width, "frame width, pixels")->check(CLI::Range(16, 4096));
  synth->add_option("--height", height, "frame height, pixels")->check(CLI::Range(4, 4096));
  synth->add_option("--gain", gain, "replay lighting gain")->check(CLI::Range(0.1, 4.0));
  add_method_options(synth);

  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
      return app.exit(e);
    } catch (const CLI::ParseError& e) {
      fail(e.what());
    }
    if (!fromString(otsu_region, params.otsu_region)) {
      fail("--otsu-region must be full or upper, not '" + otsu_region + "'");
    }
    if (!fromString(selection, params.selection)) {
      fail("--selection must be hill_climb or argmax, not '" + selection + "'");
    }
    if (!fromString(correspondence, params.correspondence)) {
      fail("--correspondence must be distance, time, index or visual, not '" + correspondence +
           "'");
    }
    if (auto error = validate(params)) {
      fail(*error);
    }
    if (*vectors) {
      return runVectors(seq, csv, params);
    }
    if (*shift) {
      return runShift(teach, replay, csv, params);
    }
    return runSynth(synth_out, shift_columns, frames, width, height, gain, params);
  } catch (const Failure& failure) {
    std::cerr << "divs-eval: error: " << failure.message << '\n';
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "divs-eval: error: " << e.what() << '\n';
    return kBadInput;
  }
}

}  // namespace

// The edge: run() turns its own errors into exit status 2; anything it still lets through
// becomes one line and exit status 1 rather than std::terminate.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (...) {
    std::cerr << "divs-eval: unknown exception\n";
  }
  return 1;
}
