// divs-sim — closed-loop teach and replay of the DiVS navigation in the simulated world.
//
//   divs-sim run SCENARIO.toml --out DIR [--save-frames] [--mode M]
//   divs-sim sweep --out DIR [--base SCENARIO.toml] [--jobs N] [--seeds 1,2,3]
//                  [--modes open_loop,paper,continuous] [--conditions nominal,dim,...]
//   divs-sim fig8 SCENARIO.toml --out DIR [--save-frames]
//
// Bad input (scenario, options, unwritable folders) prints one line and exits with status 2.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "divsnav/common/atomic_file.h"
#include "divsnav/review/sim_outputs.h"
#include "divsnav/sim/closed_loop.h"
#include "divsnav/sim/scenario.h"
#include "divsnav/sim/sweep_conditions.h"

namespace {

using divsnav::review::EstimateSeries;
using divsnav::review::PathSeries;
using divsnav::sim::ClosedLoop;
using divsnav::sim::EstimateRow;
using divsnav::sim::ReplayResult;
using divsnav::sim::RunMetrics;
using divsnav::sim::Scenario;
using divsnav::sim::SweepCondition;
using divsnav::sim::TeachResult;
using divsnav::sim::TraversalOptions;
using divsnav::sim::World;

constexpr int kExitBadInput = 2;
constexpr int kExitFailure = 1;

int fail(const std::string& message, int status = kExitBadInput) {
  std::cerr << "divs-sim: " << message << "\n";
  return status;
}

/// Replaces \a path with \a text, wholly or not at all (DESIGN.md §6).
/// \param[out] error the helper's line (path and reason) on failure.
bool writeFile(const std::string& path, std::string_view text, std::string* error) {
  if (auto e = divsnav::common::writeFileAtomically(path, text)) {
    *error = std::move(*e);
    return false;
  }
  return true;
}

bool makeDir(const std::string& dir, std::string* error) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    *error = dir + ": cannot create the output folder";
    return false;
  }
  return true;
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// ---- run ------------------------------------------------------------------------------

int runScenario(const std::string& file, const std::string& out, bool save_frames,
                const std::string& mode) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string error;
  std::optional<Scenario> scenario = divsnav::sim::loadScenario(file, &error);
  if (!scenario) {
    return fail(error);
  }
  if (!mode.empty() && !divsnav::nav::fromString(mode, scenario->nav.mode)) {
    return fail("--mode must be open_loop, paper or continuous");
  }
  if (auto e = divsnav::nav::validate(scenario->nav)) {
    return fail(*e);
  }
  if (!makeDir(out, &error)) {
    return fail(error);
  }
  std::optional<World> world = ClosedLoop::makeWorld(*scenario, &error);
  if (!world) {
    return fail(file + ": world: " + error);
  }
  TraversalOptions teach_options;
  TraversalOptions replay_options;
  if (save_frames) {
    teach_options.save_frames_dir = out + "/teach";
    replay_options.save_frames_dir = out + "/replay";
  }
  // The same flight log divsd writes (one file: the replay's times follow the teach's), under a
  // temporary name until it is complete.
  const std::string log_path = out + "/log.mcap";
  const std::string log_partial = log_path + ".tmp." + std::to_string(getpid());
  struct RemovePartial {
    std::string path;
    ~RemovePartial() {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  } remove_partial{log_partial};
  divsnav::log::FlightLogFile flight_log;
  {
    std::ifstream in(file);
    std::ostringstream text;
    text << in.rdbuf();
    const divsnav::log::FlightLogMetadata metadata = {
        {"divs-sim",
         {{"program", "divs-sim"},
          {"format", "divsnav flight log 1"},
          {"scenario", scenario->name}}},
        {"scenario", {{"scenario.toml", text.str()}}}};
    if (auto e = flight_log.open(log_partial, metadata)) {
      return fail(*e);
    }
  }
  teach_options.flight_log = &flight_log;
  replay_options.flight_log = &flight_log;
  std::optional<TeachResult> teach = ClosedLoop::teach(*scenario, *world, teach_options, &error);
  if (!teach) {
    return fail(error, kExitFailure);
  }
  replay_options.log_time_offset_ns = teach->end_time_ns + 1'000'000'000;
  std::optional<ReplayResult> replay =
      ClosedLoop::replay(*scenario, *world, *teach, replay_options, &error);
  if (!replay) {
    return fail(error, kExitFailure);
  }
  if (auto e = flight_log.close()) {
    return fail(*e);
  }
  std::error_code rename_error;
  std::filesystem::rename(log_partial, log_path, rename_error);
  if (rename_error) {
    return fail(log_path + ": " + rename_error.message());
  }
  const RunMetrics metrics = ClosedLoop::metrics(*teach, *replay);
  const std::string mode_name(divsnav::nav::toString(scenario->nav.mode));
  if (!divsnav::review::writeMetricsJson(out + "/metrics.json", metrics, scenario->name, mode_name,
                                         &error) ||
      !divsnav::review::writePathCsv(out + "/path.csv", *replay, &error) ||
      !divsnav::review::writeEstimatesCsv(out + "/estimates.csv", replay->estimates, &error) ||
      !divsnav::review::plotPaths(out + "/paths.svg", *teach, {PathSeries{mode_name, &*replay}},
                                  &error) ||
      !divsnav::review::plotShifts(out + "/shift.svg",
                                   {EstimateSeries{mode_name, &replay->estimates}}, &error) ||
      !divsnav::review::plotLikelihood(out + "/likelihood.svg", replay->estimates, &error)) {
    return fail(error);
  }
  std::printf(
      "%s (%s, %s): completed=%s final lateral %+.3f m, heading %+.2f deg, along-track %+.3f m; "
      "max |lateral| %.3f m, mean %.3f m; %d estimates, %d manoeuvres; %.1f s wall\n",
      scenario->name.c_str(),
      std::string(divsnav::sim::worldPresetName(scenario->world.preset)).c_str(), mode_name.c_str(),
      metrics.completed ? "yes" : "no", metrics.final_lateral_error_m,
      metrics.final_heading_error_deg, metrics.final_along_track_error_m,
      metrics.max_lateral_error_m, metrics.mean_abs_lateral_error_m, metrics.estimates,
      metrics.maneuvers, seconds(t0));
  std::printf(
      "wrote "
      "%s/{metrics.json,path.csv,estimates.csv,paths.svg,shift.svg,likelihood.svg,log.mcap}\n",
      out.c_str());
  return 0;
}

// ---- sweep ----------------------------------------------------------------------------

/// Runs \a jobs on \a threads worker threads; each job returns an error line or "".
std::vector<std::string> runParallel(std::vector<std::function<std::string()>>& jobs, int threads) {
  std::vector<std::string> errors(jobs.size());
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t) {
    workers.emplace_back([&] {
      for (std::size_t i = next++; i < jobs.size(); i = next++) {
        errors[i] = jobs[i]();
      }
    });
  }
  for (std::thread& w : workers) {
    w.join();
  }
  return errors;
}

struct SweepCase {
  std::string preset;
  std::string kind;  // heading | lateral
  double value = 0.0;
  divsnav::nav::ControlMode mode = divsnav::nav::ControlMode::kPaper;
  std::optional<RunMetrics> metrics;
  std::optional<ReplayResult> replay;
};

// Targets met per control mode over one or more sweeps, and how often continuous mode ended at
// least as close to the path as paper mode did in the same case.
struct SweepTotals {
  int paper_met = 0;
  int paper_cases = 0;
  int continuous_met = 0;
  int continuous_cases = 0;
  int continuous_not_worse = 0;
  // Under a condition: the continuous cases within half its targets on both errors (met with a
  // margin: how many would still be met were their errors twice as large); -1 without one.
  int continuous_within_half = -1;
  double continuous_worst_lateral_m = 0.0;    // largest |final lateral error|, continuous
  double continuous_worst_heading_deg = 0.0;  // largest |final heading error|, continuous

  void add(const SweepTotals& other) {
    paper_met += other.paper_met;
    paper_cases += other.paper_cases;
    continuous_met += other.continuous_met;
    continuous_cases += other.continuous_cases;
    continuous_not_worse += other.continuous_not_worse;
    if (other.continuous_within_half >= 0) {
      continuous_within_half = std::max(0, continuous_within_half) + other.continuous_within_half;
    }
    continuous_worst_lateral_m =
        std::max(continuous_worst_lateral_m, other.continuous_worst_lateral_m);
    continuous_worst_heading_deg =
        std::max(continuous_worst_heading_deg, other.continuous_worst_heading_deg);
  }
};

// Splits "a,b,c" at its commas (an empty string: no names).
std::vector<std::string> splitList(const std::string& list) {
  std::vector<std::string> names;
  for (std::size_t begin = 0; begin < list.size();) {
    const std::size_t comma = std::min(list.find(',', begin), list.size());
    names.push_back(list.substr(begin, comma - begin));
    begin = comma + 1;
  }
  return names;
}

// One sweep of the grid into \a out. \a condition: nullptr for the classic targets (heading
// cases within 0.10 m and 2°, lateral cases halve the offset), else that condition's targets
// for every case.
int sweepOnce(const std::string& out, const Scenario& base, int jobs,
              const std::vector<divsnav::nav::ControlMode>& modes, const SweepCondition* condition,
              SweepTotals& totals) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string error;
  if (!makeDir(out, &error)) {
    return fail(error);
  }
  const std::vector<std::string> presets = {"corridor", "entrance", "parking"};
  struct PresetRun {
    Scenario scenario;
    std::optional<World> world;
    std::optional<TeachResult> teach;
  };
  std::vector<PresetRun> runs(presets.size());
  std::vector<std::function<std::string()>> teach_jobs;
  for (std::size_t i = 0; i < presets.size(); ++i) {
    runs[i].scenario = base;
    runs[i].scenario.world.preset = *divsnav::sim::parseWorldPreset(presets[i]);
    runs[i].scenario.name = presets[i];
    teach_jobs.emplace_back([&runs, i]() -> std::string {
      std::string e;
      runs[i].world = ClosedLoop::makeWorld(runs[i].scenario, &e);
      if (!runs[i].world) {
        return e;
      }
      runs[i].teach = ClosedLoop::teach(runs[i].scenario, *runs[i].world, {}, &e);
      return runs[i].teach ? std::string() : e;
    });
  }
  for (const std::string& e : runParallel(teach_jobs, jobs)) {
    if (!e.empty()) {
      return fail(e, kExitFailure);
    }
  }
  std::fprintf(stderr, "divs-sim sweep: 3 teaches done (%.0f s)\n", seconds(t0));

  std::vector<SweepCase> cases;
  using divsnav::nav::ControlMode;
  for (const std::string& preset : presets) {
    for (const ControlMode mode : modes) {
      for (double h : {-10.0, -5.0, -2.0, 2.0, 5.0, 10.0}) {
        cases.push_back(SweepCase{preset, "heading", h, mode, std::nullopt, std::nullopt});
      }
      for (double y : {-0.25, 0.25}) {
        cases.push_back(SweepCase{preset, "lateral", y, mode, std::nullopt, std::nullopt});
      }
    }
  }
  std::vector<std::function<std::string()>> replay_jobs;
  std::atomic<int> done{0};
  for (SweepCase& c : cases) {
    replay_jobs.emplace_back([&, pc = &c]() -> std::string {
      const std::size_t p = static_cast<std::size_t>(
          std::find(presets.begin(), presets.end(), pc->preset) - presets.begin());
      Scenario s = runs[p].scenario;
      s.nav.mode = pc->mode;
      s.replay_heading_offset_deg = pc->kind == "heading" ? pc->value : 0.0;
      s.replay_lateral_offset_m = pc->kind == "lateral" ? pc->value : 0.0;
      TraversalOptions options;
      options.keep_shift_vectors = false;
      std::string e;
      pc->replay = ClosedLoop::replay(s, *runs[p].world, *runs[p].teach, options, &e);
      if (!pc->replay) {
        return pc->preset + ": " + e;
      }
      pc->metrics = ClosedLoop::metrics(*runs[p].teach, *pc->replay);
      std::fprintf(stderr, "divs-sim sweep: %d/%zu done\n", ++done, replay_jobs.size());
      return {};
    });
  }
  for (const std::string& e : runParallel(replay_jobs, jobs)) {
    if (!e.empty()) {
      return fail(e, kExitFailure);
    }
  }

  // Both tables are built in memory and each replaces its file whole once complete.
  std::ostringstream csv;
  csv << "preset,mode,offset_kind,offset,completed,final_lateral_error_m,final_heading_error_deg,"
         "max_lateral_error_m,mean_abs_lateral_error_m,final_along_track_error_m,"
         "final_position_error_m,maneuvers,target_met\n";
  std::ostringstream md;
  md << "| preset | mode | offset | completed | final lateral [m] | final heading [deg] | "
        "max lateral [m] | along-track [m] | manoeuvres | target |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  int met = 0, closed = 0;
  for (const SweepCase& c : cases) {
    const RunMetrics& m = *c.metrics;
    bool target;
    if (condition != nullptr) {
      target = m.completed && std::abs(m.final_lateral_error_m) <= condition->target_lateral_m &&
               std::abs(m.final_heading_error_deg) <= condition->target_heading_deg;
    } else if (c.kind == "heading") {
      target = m.completed && std::abs(m.final_lateral_error_m) <= 0.10 &&
               std::abs(m.final_heading_error_deg) <= 2.0;
    } else {
      target = m.completed && std::abs(m.final_lateral_error_m) <= 0.5 * std::abs(c.value);
    }
    if (c.mode != ControlMode::kOpenLoop) {
      ++closed;
      met += target ? 1 : 0;
    }
    if (c.mode == ControlMode::kPaper) {
      ++totals.paper_cases;
      totals.paper_met += target ? 1 : 0;
    }
    if (c.mode == ControlMode::kContinuous) {
      ++totals.continuous_cases;
      totals.continuous_met += target ? 1 : 0;
      if (condition != nullptr) {
        const bool within_half =
            m.completed && std::abs(m.final_lateral_error_m) <= 0.5 * condition->target_lateral_m &&
            std::abs(m.final_heading_error_deg) <= 0.5 * condition->target_heading_deg;
        totals.continuous_within_half =
            std::max(0, totals.continuous_within_half) + (within_half ? 1 : 0);
      }
      totals.continuous_worst_lateral_m = std::max(
          totals.continuous_worst_lateral_m, m.completed ? std::abs(m.final_lateral_error_m)
                                                         : std::numeric_limits<double>::infinity());
      totals.continuous_worst_heading_deg =
          std::max(totals.continuous_worst_heading_deg,
                   m.completed ? std::abs(m.final_heading_error_deg)
                               : std::numeric_limits<double>::infinity());
      for (const SweepCase& other : cases) {
        if (other.mode == ControlMode::kPaper && other.preset == c.preset && other.kind == c.kind &&
            other.value == c.value) {
          totals.continuous_not_worse +=
              std::abs(m.final_lateral_error_m) <= std::abs(other.metrics->final_lateral_error_m)
                  ? 1
                  : 0;
        }
      }
    }
    const std::string mode(divsnav::nav::toString(c.mode));
    char offset[32];
    std::snprintf(offset, sizeof offset, c.kind == "heading" ? "%+g deg" : "%+g m", c.value);
    char line[512];
    std::snprintf(line, sizeof line, "%s,%s,%s,%g,%d,%.4f,%.3f,%.4f,%.4f,%.4f,%.4f,%d,%d\n",
                  c.preset.c_str(), mode.c_str(), c.kind.c_str(), c.value, m.completed ? 1 : 0,
                  m.final_lateral_error_m, m.final_heading_error_deg, m.max_lateral_error_m,
                  m.mean_abs_lateral_error_m, m.final_along_track_error_m, m.final_position_error_m,
                  m.maneuvers, target ? 1 : 0);
    csv << line;
    std::snprintf(
        line, sizeof line, "| %s | %s | %s | %s | %+.3f | %+.2f | %.3f | %+.3f | %d | %s |\n",
        c.preset.c_str(), mode.c_str(), offset, m.completed ? "yes" : "no", m.final_lateral_error_m,
        m.final_heading_error_deg, m.max_lateral_error_m, m.final_along_track_error_m, m.maneuvers,
        c.mode == ControlMode::kOpenLoop ? "-" : (target ? "met" : "missed"));
    md << line;
  }
  if (condition != nullptr) {
    char targets[160];
    std::snprintf(targets, sizeof targets,
                  "\nCondition %s (%s). Targets (closed-loop rows): |lateral| <= %.2f m and "
                  "|heading| <= %g deg. Met: ",
                  std::string(condition->name).c_str(), std::string(condition->description).c_str(),
                  condition->target_lateral_m, condition->target_heading_deg);
    md << targets << met << " of " << closed << ".\n";
  } else {
    md << "\nTargets (closed-loop rows): heading cases |lateral| <= 0.10 m and |heading| <= 2 "
          "deg; lateral cases at least halve the offset. Met: "
       << met << " of " << closed << ".\n";
  }
  if (!writeFile(out + "/sweep.csv", csv.str(), &error) ||
      !writeFile(out + "/sweep.md", md.str(), &error)) {
    return fail(error);
  }

  // Fig. 12-style plots per preset and mode: the heading-offset replays over the teach.
  for (std::size_t p = 0; p < presets.size(); ++p) {
    for (const ControlMode mode : modes) {
      std::vector<PathSeries> series;
      std::vector<std::string> labels;
      for (const SweepCase& c : cases) {
        if (c.preset == presets[p] && c.mode == mode) {
          char label[32];
          std::snprintf(label, sizeof label, c.kind == "heading" ? "%+g deg" : "%+g m", c.value);
          series.push_back(PathSeries{label, &*c.replay});
        }
      }
      const std::string file =
          out + "/" + presets[p] + "_" + std::string(divsnav::nav::toString(mode)) + "_paths.svg";
      if (!divsnav::review::plotPaths(file, *runs[p].teach, series, &error)) {
        return fail(error);
      }
    }
  }
  std::printf("sweep: %zu replays in %.0f s; targets met in %d of %d closed-loop cases\n",
              cases.size(), seconds(t0), met, closed);
  std::printf("wrote %s/sweep.csv, %s/sweep.md and %s/*_paths.svg\n", out.c_str(), out.c_str(),
              out.c_str());
  return 0;
}

// The summary cells of \a totals: "-" for what a mode left out of the sweep did not measure.
std::string summaryCells(const SweepTotals& totals) {
  const auto of = [](int met, int cases) {
    return cases > 0 ? std::to_string(met) + " of " + std::to_string(cases) : std::string("-");
  };
  const bool both = totals.paper_cases > 0 && totals.continuous_cases > 0;
  std::string worst = "- | -";
  if (totals.continuous_cases > 0) {
    char cells[64];
    std::snprintf(cells, sizeof cells, "%.3f | %.2f", totals.continuous_worst_lateral_m,
                  totals.continuous_worst_heading_deg);
    worst = cells;
  }
  return of(totals.paper_met, totals.paper_cases) + " | " +
         of(totals.continuous_met, totals.continuous_cases) + " | " +
         (totals.continuous_within_half >= 0
              ? of(totals.continuous_within_half, totals.continuous_cases)
              : std::string("-")) +
         " | " +
         (both ? of(totals.continuous_not_worse, totals.continuous_cases) : std::string("-")) +
         " | " + worst;
}

constexpr const char* kSummaryHeader =
    "| world seed | paper: targets met | continuous: targets met | continuous: within half "
    "the targets | continuous at least as close as paper | continuous: worst final lateral [m] "
    "| continuous: worst final heading [deg] |\n|---|---|---|---|---|---|---|\n";

// The sweep of \a base (under \a condition, nullptr: the classic targets) on the base
// scenario's world or once per world seed of \a seeds, each into OUT/seed-K/; \a md gets the
// summary table's rows and \a all the totals over them.
int sweepSeeds(const std::string& out, const Scenario& base, int jobs,
               const std::vector<std::uint64_t>& seeds,
               const std::vector<divsnav::nav::ControlMode>& modes, const SweepCondition* condition,
               std::ostringstream& md, SweepTotals& all) {
  if (seeds.empty()) {
    if (const int status = sweepOnce(out, base, jobs, modes, condition, all); status != 0) {
      return status;
    }
    md << "| " << base.world.seed << " | " << summaryCells(all) << " |\n";
    return 0;
  }
  for (const std::uint64_t seed : seeds) {
    Scenario seeded = base;
    seeded.world.seed = seed;
    SweepTotals totals;
    const std::string dir = out + "/seed-" + std::to_string(seed);
    if (const int status = sweepOnce(dir, seeded, jobs, modes, condition, totals); status != 0) {
      return status;
    }
    md << "| " << seed << " | " << summaryCells(totals) << " |\n";
    all.add(totals);
  }
  md << "| all | " << summaryCells(all) << " |\n";
  return 0;
}

// The sweep, on the base scenario's world or once per world seed of \a seeds (each into
// OUT/seed-K/, with OUT/summary.md over them): one seed's layout can flatter a change. With
// \a condition_list, once per named condition into OUT/<condition>/ (each with its
// summary.md), and OUT/summary.md with one table per condition.
int sweep(const std::string& out, const std::string& base_file, int jobs,
          const std::vector<std::uint64_t>& seeds, const std::string& mode_list,
          const std::string& condition_list) {
  const std::vector<std::string> mode_names = splitList(mode_list);
  using divsnav::nav::ControlMode;
  std::vector<ControlMode> modes;
  for (const ControlMode mode :
       {ControlMode::kOpenLoop, ControlMode::kPaper, ControlMode::kContinuous}) {
    const std::string_view name = divsnav::nav::toString(mode);
    if (mode_names.empty() ||
        std::find(mode_names.begin(), mode_names.end(), name) != mode_names.end()) {
      modes.push_back(mode);
    }
  }
  for (const std::string& name : mode_names) {
    ControlMode mode{};
    if (!divsnav::nav::fromString(name, mode)) {
      return fail("--modes takes open_loop, paper and continuous, not '" + name + "'");
    }
  }
  std::vector<const SweepCondition*> conditions;
  for (const std::string& name : splitList(condition_list)) {
    const SweepCondition* condition = divsnav::sim::findSweepCondition(name);
    if (condition == nullptr) {
      std::string known;
      for (const SweepCondition& c : divsnav::sim::sweepConditions()) {
        known += (known.empty() ? "" : ", ") + std::string(c.name);
      }
      return fail("--conditions takes " + known + ", not '" + name + "'");
    }
    conditions.push_back(condition);
  }
  std::string error;
  Scenario base;
  if (!base_file.empty()) {
    auto s = divsnav::sim::loadScenario(base_file, &error);
    if (!s) {
      return fail(error);
    }
    base = std::move(*s);
  } else {
    auto s = divsnav::sim::parseScenario("", "<defaults>", &error);
    base = std::move(*s);
  }
  if (conditions.empty()) {
    if (seeds.empty()) {
      SweepTotals totals;
      return sweepOnce(out, base, jobs, modes, nullptr, totals);
    }
    if (!makeDir(out, &error)) {
      return fail(error);
    }
    std::ostringstream md;
    md << kSummaryHeader;
    SweepTotals all;
    if (const int status = sweepSeeds(out, base, jobs, seeds, modes, nullptr, md, all);
        status != 0) {
      return status;
    }
    if (!writeFile(out + "/summary.md", md.str(), &error)) {
      return fail(error);
    }
    std::printf("wrote %s/summary.md over %zu world seeds\n", out.c_str(), seeds.size());
    return 0;
  }
  if (!makeDir(out, &error)) {
    return fail(error);
  }
  std::ostringstream summary;
  for (const SweepCondition* condition : conditions) {
    Scenario conditioned = base;
    divsnav::sim::applySweepCondition(*condition, conditioned);
    const std::string dir = out + "/" + std::string(condition->name);
    std::ostringstream md;
    char title[256];
    std::snprintf(title, sizeof title, "## %s (%s): every case within %.2f m and %g deg\n\n",
                  std::string(condition->name).c_str(), std::string(condition->description).c_str(),
                  condition->target_lateral_m, condition->target_heading_deg);
    md << title << kSummaryHeader;
    SweepTotals all;
    if (const int status = sweepSeeds(dir, conditioned, jobs, seeds, modes, condition, md, all);
        status != 0) {
      return status;
    }
    if (!writeFile(dir + "/summary.md", md.str(), &error)) {
      return fail(error);
    }
    summary << (summary.tellp() > 0 ? "\n" : "") << md.str();
    // Rewritten after each condition: a long sweep's finished conditions are readable early.
    if (!writeFile(out + "/summary.md", summary.str(), &error)) {
      return fail(error);
    }
  }
  std::printf("wrote %s/summary.md over %zu conditions\n", out.c_str(), conditions.size());
  return 0;
}

// ---- fig8 -----------------------------------------------------------------------------

int fig8(const std::string& file, const std::string& out, bool save_frames) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string error;
  std::optional<Scenario> scenario = divsnav::sim::loadScenario(file, &error);
  if (!scenario) {
    return fail(error);
  }
  if (!makeDir(out, &error)) {
    return fail(error);
  }
  std::optional<World> world = ClosedLoop::makeWorld(*scenario, &error);
  if (!world) {
    return fail(file + ": world: " + error);
  }
  Scenario central = *scenario;
  central.teach_initial_turn_deg = 0.0;
  TraversalOptions options;
  if (save_frames) {
    options.save_frames_dir = out + "/central";
  }
  std::optional<TeachResult> reference = ClosedLoop::teach(central, *world, options, &error);
  if (!reference) {
    return fail(error, kExitFailure);
  }
  const std::vector<double> turns = {-10.0, -5.0, -2.0, 2.0, 5.0, 10.0};
  std::vector<std::vector<EstimateRow>> results(turns.size());
  std::vector<std::function<std::string()>> jobs;
  for (std::size_t i = 0; i < turns.size(); ++i) {
    jobs.emplace_back([&, i]() -> std::string {
      Scenario other = central;
      other.teach_initial_turn_deg = turns[i];
      TraversalOptions o;
      o.keep_shift_vectors = false;
      if (save_frames) {
        char name[32];
        std::snprintf(name, sizeof name, "/turn_%+g", turns[i]);
        o.save_frames_dir = out + name;
      }
      std::string e;
      auto rows = ClosedLoop::compare(other, *world, *reference, o, &e);
      if (!rows) {
        return e;
      }
      results[i] = std::move(*rows);
      return {};
    });
  }
  for (const std::string& e : runParallel(jobs, 2)) {
    if (!e.empty()) {
      return fail(e, kExitFailure);
    }
  }
  std::ostringstream csv;  // replaces fig8.csv whole once complete
  csv << "initial_turn_deg,pairing,distance,teach_index,shift,confidence\n";
  std::vector<EstimateSeries> series;
  std::vector<std::string> labels(turns.size());
  for (std::size_t i = 0; i < turns.size(); ++i) {
    char label[32];
    std::snprintf(label, sizeof label, "%+g deg", turns[i]);
    labels[i] = label;
    double mean = 0.0;
    for (std::size_t k = 0; k < results[i].size(); ++k) {
      const EstimateRow& r = results[i][k];
      csv << turns[i] << "," << k << "," << r.estimate.distance_m << "," << r.estimate.teach_index
          << "," << r.estimate.shift_columns << "," << r.estimate.confidence << "\n";
      mean += r.estimate.shift_columns;
    }
    mean /= std::max<std::size_t>(results[i].size(), 1);
    std::printf("initial turn %+5.1f deg: %zu pairings, mean shift %+.2f columns\n", turns[i],
                results[i].size(), mean);
  }
  if (!writeFile(out + "/fig8.csv", csv.str(), &error)) {
    return fail(error);
  }
  for (std::size_t i = 0; i < turns.size(); ++i) {
    series.push_back(EstimateSeries{labels[i], &results[i]});
  }
  if (!divsnav::review::plotShifts(out + "/fig8.svg", series, &error)) {
    return fail(error);
  }
  std::printf("wrote %s/fig8.csv and %s/fig8.svg (%.0f s)\n", out.c_str(), out.c_str(),
              seconds(t0));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"divs-sim: closed-loop DiVS teach and replay in a simulated world"};
  app.require_subcommand(1);
  std::string scenario, out, mode, base;
  bool save_frames = false;
  int jobs = 2;

  CLI::App* run = app.add_subcommand("run", "teach and replay one scenario");
  run->add_option("scenario", scenario, "scenario TOML file")->required();
  run->add_option("--out", out, "output folder")->required();
  run->add_flag("--save-frames", save_frames, "write teach/ and replay/ sequence folders");
  run->add_option("--mode", mode, "override control.mode: open_loop | paper | continuous");

  CLI::App* sw = app.add_subcommand("sweep", "the paper's grid of initial offsets, 3 presets");
  sw->add_option("--out", out, "output folder")->required();
  sw->add_option("--base", base, "scenario whose settings every case starts from");
  sw->add_option("--jobs", jobs, "worker threads")->check(CLI::Range(1, 64));
  std::vector<std::uint64_t> seeds;
  sw->add_option("--seeds", seeds,
                 "world seeds: one sweep per seed into OUT/seed-K/, and OUT/summary.md")
      ->delimiter(',');
  // One string split here: CLI11's vector<string> option trips GCC 12's -Wnull-dereference.
  std::string sweep_modes;
  sw->add_option("--modes", sweep_modes,
                 "control modes to run: open_loop,paper,continuous (default: all three)");
  std::string sweep_conditions;
  sw->add_option("--conditions", sweep_conditions,
                 "replay conditions, one sweep each into OUT/<condition>/: nominal,dim,bright,"
                 "moving,removed,wheel_radius,wheel_difference,noise (default: the base's own, "
                 "classic targets)");

  CLI::App* f8 = app.add_subcommand("fig8", "offline Fig. 8: teach paths with initial turns");
  f8->add_option("scenario", scenario, "scenario TOML file")->required();
  f8->add_option("--out", out, "output folder")->required();
  f8->add_flag("--save-frames", save_frames, "write the sequence folders for divs-eval");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "divs-sim: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (*run) {
    return runScenario(scenario, out, save_frames, mode);
  }
  if (*sw) {
    return sweep(out, base, jobs, seeds, sweep_modes, sweep_conditions);
  }
  return fig8(scenario, out, save_frames);
}
