#pragma once

// Seeded generator of fuzzed control-socket request lines: valid requests of every command,
// mutated (byte flips, insertions and deletions, JSON tokens, spliced pieces, swapped values),
// plus occasional oversized lines, deep nesting and raw bytes. Header-only and deterministic
// for a seed, so a failure is reproducible; used against ControlServer in the tests and against
// divsd itself (DESIGN.md §6: every parser is fuzzed).

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace divsnav::daemon::testing {

/// \brief Makes request lines. Every line is non-empty and has no '\n' in it (so each one sent
/// with its '\n' gets exactly one reply, or a `too_large` reply and a dropped connection), and
/// is never "\r" alone. Not thread-safe.
class RequestFuzzer {
 public:
  /// \brief Fuzzes the requests of seeds(\a dump_path): a daemon's dump-log writes there (and
  /// to paths mutated from it, so best in a directory of the test's own).
  explicit RequestFuzzer(std::uint64_t seed,
                         const std::string& dump_path = "/tmp/divsnav-fuzz.mcap")
      : rng_(seed), seeds_(seeds(dump_path)) {}

  /// \brief Valid request lines (without '\n'), one or more per command; dump-log's output
  /// goes to \a dump_path.
  static std::vector<std::string> seeds(const std::string& dump_path) {
    return {
        R"({"v":1,"id":1,"cmd":"status"})",
        R"({"v":1,"id":2,"cmd":"status","args":{}})",
        R"({"v":1,"id":3,"cmd":"teach.start","args":{"name":"hall"}})",
        R"({"v":1,"id":4,"cmd":"teach.start"})",
        R"({"v":1,"id":5,"cmd":"teach.stop"})",
        R"({"v":1,"id":6,"cmd":"replay.start","args":{"route":"latest"}})",
        R"({"v":1,"id":7,"cmd":"replay.start","args":{"route":"hall"}})",
        R"({"v":1,"id":8,"cmd":"replay.stop"})",
        R"({"v":1,"id":9,"cmd":"pause"})",
        R"({"v":1,"id":10,"cmd":"resume"})",
        R"({"v":1,"id":11,"cmd":"recover"})",
        R"({"v":1,"id":12,"cmd":"routes.list"})",
        R"({"v":1,"id":13,"cmd":"routes.show","args":{"name":"hall"}})",
        R"({"v":1,"id":14,"cmd":"routes.delete","args":{"name":"fuzz_victim"}})",
        R"({"v":1,"id":15,"cmd":"dump-log","args":{"out":")" + dump_path + R"(","since_s":5}})",
        R"({"v":1,"id":16,"cmd":"sim.button","args":{"press":"short"}})",
        R"({"v":1,"id":17,"cmd":"sim.button","args":{"press":"long"}})",
        R"({"v":1,"id":18,"cmd":"sim.fault","args":{"kind":"camera_stale","for_s":0.5}})",
        R"({"v":1,"id":19,"cmd":"sim.fault","args":{"kind":"bus_off","for_s":1}})",
        R"({"v":1,"id":20,"cmd":"sim.place","args":{"heading_deg":5,"lateral_m":-0.2}})",
    };
  }

  /// \brief The next line.
  std::string next() {
    const auto& corpus = seeds_;
    std::string line;
    const unsigned kind = pick(100);
    if (kind < 2) {
      line = corpus[pick(corpus.size())];  // a valid request now and then
    } else if (kind < 4) {
      line.assign(5000 + pick(20000), static_cast<char>('a' + pick(26)));  // oversized
    } else if (kind < 6) {
      const std::size_t depth = 1 + pick(3000);  // deep nesting, mostly within the size limit
      line.assign(depth, pick(2) != 0 ? '[' : '{');
    } else if (kind < 8) {
      line.resize(1 + pick(200));
      for (auto& c : line) {
        c = static_cast<char>(pick(256));
      }
    } else {
      line = corpus[pick(corpus.size())];
      const unsigned operations = 1 + pick(6);
      for (unsigned i = 0; i < operations; ++i) {
        mutate(line, corpus);
      }
    }
    for (auto& c : line) {
      if (c == '\n') {
        c = ' ';
      }
    }
    if (line.empty() || line == "\r") {
      line = "{}";
    }
    return line;
  }

 private:
  unsigned pick(std::size_t n) { return static_cast<unsigned>(rng_() % n); }

  void mutate(std::string& line, const std::vector<std::string>& corpus) {
    static constexpr std::array<std::string_view, 30> kTokens = {"{",
                                                                 "}",
                                                                 "[",
                                                                 "]",
                                                                 "\"",
                                                                 ":",
                                                                 ",",
                                                                 "null",
                                                                 "true",
                                                                 "false",
                                                                 "1e999",
                                                                 "-1e999",
                                                                 "-0",
                                                                 "NaN",
                                                                 "0.5",
                                                                 "1e308",
                                                                 "\\u0000",
                                                                 "\\ud800",
                                                                 "\xff",
                                                                 "\xc3",
                                                                 "\"v\":2",
                                                                 "\"id\":\"x\"",
                                                                 "\"cmd\":\"status\"",
                                                                 "\"args\":[]",
                                                                 "9223372036854775808",
                                                                 "../..",
                                                                 "\"latest\"",
                                                                 "\"camera_blank\"",
                                                                 "  ",
                                                                 "\r"};
    const std::size_t at = line.empty() ? 0 : pick(line.size() + 1);
    switch (pick(7)) {
      case 0:  // flip a bit
        if (!line.empty()) {
          line[at % line.size()] = static_cast<char>(line[at % line.size()] ^ (1 << pick(8)));
        }
        break;
      case 1:  // insert a random byte
        line.insert(at, 1, static_cast<char>(pick(256)));
        break;
      case 2:  // delete a range
        if (!line.empty()) {
          const std::size_t from = at % line.size();
          line.erase(from, 1 + pick(16));
        }
        break;
      case 3: {  // insert a token
        const auto token = kTokens[pick(kTokens.size())];
        line.insert(at, token.data(), token.size());
        break;
      }
      case 4: {  // splice in a piece of another seed
        const std::string& other = corpus[pick(corpus.size())];
        const std::size_t from = pick(other.size());
        line.insert(at, other, from, 1 + pick(other.size() - from));
        break;
      }
      case 5: {  // replace a value (after a ':') by a token
        const auto colon = line.find(':', at);
        if (colon != std::string::npos) {
          auto end = line.find_first_of(",}", colon + 1);
          if (end == std::string::npos) {
            end = line.size();
          }
          const auto token = kTokens[pick(kTokens.size())];
          line.replace(colon + 1, end - colon - 1, token.data(), token.size());
        }
        break;
      }
      default: {  // duplicate a range
        if (!line.empty()) {
          const std::size_t from = at % line.size();
          const std::string piece = line.substr(from, 1 + pick(32));
          line.insert(from, piece);
        }
        break;
      }
    }
  }

  std::mt19937_64 rng_;
  std::vector<std::string> seeds_;
};

}  // namespace divsnav::daemon::testing
