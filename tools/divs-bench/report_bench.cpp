// divs-report-bench — "an hour of replay reports in under a minute" (issue 11): writes a
// synthetic flight log once (synthetic_flight_log.h: a 5-minute teach, then a one-hour replay
// of its route, at divsd's rates and sizes, through the project's own writers), then times
// divs-report's work on it: review::loadFlightLog() and review::renderReportHtml(). Google
// Benchmark; --benchmark_format=json for machines. Own options (before Google Benchmark's):
// --replay-s=S (default 3600), --teach-s=S (default 300), --log=PATH (keep the log there;
// default a temporary file, removed at exit). Prints on stderr whether the report took under
// 60 s.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "divsnav/review/flight_log_data.h"
#include "divsnav/review/report_html.h"
#include "synthetic_flight_log.h"

namespace {

std::filesystem::path g_log;
double g_total_s = 0.0;

void loadAndRender(benchmark::State& state) {
  std::uint64_t messages = 0;
  std::size_t html_bytes = 0;
  double load_s = 0.0;
  double render_s = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    divsnav::review::FlightLogData data;
    if (auto e = divsnav::review::loadFlightLog(g_log, data)) {
      state.SkipWithError(e->c_str());
      return;
    }
    const auto t1 = std::chrono::steady_clock::now();
    const std::string html = divsnav::review::renderReportHtml(data);
    const auto t2 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(html.data());
    messages = data.message_count;
    html_bytes = html.size();
    load_s = std::chrono::duration<double>(t1 - t0).count();
    render_s = std::chrono::duration<double>(t2 - t1).count();
    g_total_s = load_s + render_s;
  }
  state.counters["messages"] = static_cast<double>(messages);
  state.counters["html_bytes"] = static_cast<double>(html_bytes);
  state.counters["load_s"] = load_s;
  state.counters["render_s"] = render_s;
}

}  // namespace

int main(int argc, char** argv) {
  double replay_s = 3600.0;
  double teach_s = 300.0;
  std::string keep;
  int out = 1;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    const auto value = [&](const char* name) -> const char* {
      const std::size_t n = std::strlen(name);
      return arg.compare(0, n, name) == 0 ? argv[a] + n : nullptr;
    };
    if (const char* v = value("--replay-s=")) {
      replay_s = std::stod(v);
    } else if (const char* v2 = value("--teach-s=")) {
      teach_s = std::stod(v2);
    } else if (const char* v3 = value("--log=")) {
      keep = v3;
    } else {
      argv[out++] = argv[a];
    }
  }
  argc = out;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 2;
  }
  g_log = keep.empty() ? std::filesystem::temp_directory_path() /
                             ("divs-report-bench-" + std::to_string(getpid()) + ".mcap")
                       : std::filesystem::path(keep);
  const auto t0 = std::chrono::steady_clock::now();
  divsnav::bench::SyntheticFlightLog written;
  if (auto e = divsnav::bench::writeSyntheticFlightLog(g_log, teach_s, replay_s, written)) {
    std::fprintf(stderr, "divs-report-bench: %s\n", e->c_str());
    return 1;
  }
  std::fprintf(stderr,
               "divs-report-bench: wrote %s: %.0f s teach + %.0f s replay, %llu messages, "
               "%.1f MB (%.0f s)\n",
               g_log.string().c_str(), teach_s, replay_s,
               static_cast<unsigned long long>(written.messages),
               static_cast<double>(written.bytes) / 1e6,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  benchmark::RegisterBenchmark("ReportLoadAndRender", loadAndRender)
      ->Unit(benchmark::kSecond)
      ->Iterations(1)
      ->UseRealTime();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::fprintf(stderr, "divs-report-bench: load + render %.1f s (target < 60 s: %s)\n", g_total_s,
               g_total_s < 60.0 ? "met" : "MISSED");
  if (keep.empty()) {
    std::error_code ec;
    std::filesystem::remove(g_log, ec);
  }
  return 0;
}
