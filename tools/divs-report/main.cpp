// divs-report LOG.mcap|SIM_OUT_DIR --out DIR: the review report of a flight log, a
// self-contained DIR/index.html (DESIGN.md §4). SIM_OUT_DIR is a `divs-sim run --out` folder
// (its log.mcap is read). Progress on stderr while reading (a bar on a terminal; otherwise a
// line per quarter of a log that takes over 2 s). Bad input (missing file, not
// an MCAP flight log, unwritable --out) prints one line and exits with status 2, leaving no
// index.html behind.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <system_error>

#include "divsnav/common/atomic_file.h"
#include "divsnav/review/flight_log_data.h"
#include "divsnav/review/report_html.h"

namespace {

constexpr int kExitBadInput = 2;

int fail(const std::string& message) {
  std::cerr << "divs-report: " << message << "\n";
  return kExitBadInput;
}

/// Creates \a dir and checks a file can be written in it.
std::optional<std::string> checkOutputDir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    return "cannot create the output folder " + dir.string() +
           (ec ? ": " + ec.message() : std::string(": not a folder"));
  }
  const std::filesystem::path probe =
      dir / (".divs-report-probe-" + std::to_string(static_cast<long long>(getpid())));
  {
    std::ofstream out(probe);
    if (!out) {
      return "cannot write in the output folder " + dir.string();
    }
  }
  std::filesystem::remove(probe, ec);
  return std::nullopt;
}

int run(int argc, char** argv) {
  CLI::App app{"divs-report: the review report (index.html) of a divsnav flight log"};
  std::string input;
  std::string out;
  app.add_option("log", input, "flight log (LOG.mcap) or a divs-sim run --out folder")->required();
  app.add_option("--out", out, "output folder (index.html is written there)")->required();
  std::string progress_mode = "auto";
  app.add_option("--progress", progress_mode,
                 "progress on stderr: bar (redrawn in place), lines (one per quarter), none, or "
                 "auto (a bar on a terminal, else lines once reading takes over 2 s)")
      ->check(CLI::IsMember({"auto", "bar", "lines", "none"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(e.what());
  }

  std::filesystem::path log_path = input;
  std::error_code ec;
  if (std::filesystem::is_directory(log_path, ec)) {
    log_path /= "log.mcap";
    if (!std::filesystem::exists(log_path, ec)) {
      return fail(input + " is a folder without log.mcap (expected a divs-sim run --out folder)");
    }
  }
  if (auto e = divsnav::review::checkFlightLog(log_path)) {
    return fail(*e);
  }
  const std::filesystem::path out_dir = out;
  if (auto e = checkOutputDir(out_dir)) {
    return fail(*e);
  }

  // Progress on stderr (--progress auto). On a terminal: a bar redrawn in place every 100 ms.
  // Otherwise (a CI log, a pipe): a plain line at each quarter, once reading has taken over
  // 2 s (a short log stays quiet: its only stderr line is an error, if any).
  const auto start = std::chrono::steady_clock::now();
  const bool tty =
      progress_mode == "bar" || (progress_mode == "auto" && isatty(STDERR_FILENO) == 1);
  const auto quiet_for =
      progress_mode == "lines" ? std::chrono::seconds(0) : std::chrono::seconds(2);
  auto last_draw = start - std::chrono::seconds(1);
  bool drew = false;
  int quarters_told = 0;
  const auto progress = [&](std::uint64_t read, std::uint64_t total) {
    const auto now = std::chrono::steady_clock::now();
    const double fraction =
        total == 0 ? 0.0 : std::min(1.0, static_cast<double>(read) / static_cast<double>(total));
    if (progress_mode == "none") {
      return;
    }
    if (!tty) {
      const int quarter = static_cast<int>(fraction * 4.0);
      if (quarter > quarters_told && now - start >= quiet_for) {
        quarters_told = quarter;
        std::cerr << "divs-report: read " << 25 * quarter << "% (" << read << " of " << total
                  << " messages)\n";
      }
      return;
    }
    if (now - last_draw < std::chrono::milliseconds(100) && read != total) {
      return;
    }
    last_draw = now;
    drew = true;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth);
    std::cerr << "\rreading [" << std::string(filled, '#') << std::string(kWidth - filled, ' ')
              << "] " << read << '/' << total << " messages" << std::flush;
  };
  divsnav::review::FlightLogData data;
  const auto error = divsnav::review::loadFlightLog(log_path, data, progress);
  if (drew) {
    std::cerr << '\n';
  }
  if (error) {
    return fail(*error);
  }
  const auto read_done = std::chrono::steady_clock::now();
  const std::string html = divsnav::review::renderReportHtml(data);
  const std::filesystem::path index = out_dir / "index.html";
  if (auto e = divsnav::common::writeFileAtomically(index, html)) {
    return fail(*e);
  }
  const auto end = std::chrono::steady_clock::now();
  const auto ms = [](auto d) {
    return std::chrono::duration_cast<std::chrono::milliseconds>(d).count();
  };
  std::cout << "wrote " << index.string() << " (" << data.message_count << " messages; read "
            << ms(read_done - start) << " ms, report " << ms(end - read_done) << " ms, "
            << html.size() << " bytes)\n";
  return 0;
}

}  // namespace

// The edge: an exception run() lets through (CLI11, std::bad_alloc) becomes one line and exit
// status 1 rather than std::terminate.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "divs-report: " << e.what() << '\n';
  } catch (...) {
    std::cerr << "divs-report: unknown exception\n";
  }
  return 1;
}
