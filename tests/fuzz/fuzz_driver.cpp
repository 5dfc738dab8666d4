// A deterministic stand-in for libFuzzer's driver, so every fuzz target runs in the ordinary
// GCC build and under ASan/UBSan in tools/check: each corpus file, then a fixed number of
// seeded mutations of them (byte flips, insertions, deletions, splices and tokens that parsers
// trip on). Built with clang and -DDIVSNAV_LIBFUZZER=ON the same targets link against the real
// libFuzzer instead (coverage-guided, for long runs by hand).
//
//   fuzz_<name> [--iterations N] [--seed S] CORPUS_DIR...

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Input = std::vector<std::uint8_t>;

const char* const kTokens[] = {",",      "\n", "\r\n", "-", "0", "1e308", "-1e308", "nan",  "inf",
                               "1e-320", "  ", "\"",   "#", "[", "]",     "=",      "\xff", "\x00"};

Input mutate(const std::vector<Input>& corpus, std::mt19937_64& rng) {
  Input input = corpus.empty() ? Input{} : corpus[rng() % corpus.size()];
  const int operations = 1 + static_cast<int>(rng() % 8);
  for (int i = 0; i < operations; ++i) {
    const std::size_t at = input.empty() ? 0 : rng() % (input.size() + 1);
    switch (rng() % 7) {
      case 0:
        if (!input.empty()) {
          input[at % input.size()] ^= static_cast<std::uint8_t>(1U << (rng() % 8));
        }
        break;
      case 1:
        input.insert(input.begin() + static_cast<std::ptrdiff_t>(at),
                     static_cast<std::uint8_t>(rng()));
        break;
      case 2:
        if (!input.empty()) {
          const std::size_t n = 1 + rng() % std::min<std::size_t>(input.size(), 16);
          const std::size_t from = rng() % (input.size() - n + 1);
          input.erase(input.begin() + static_cast<std::ptrdiff_t>(from),
                      input.begin() + static_cast<std::ptrdiff_t>(from + n));
        }
        break;
      case 3: {
        const char* token = kTokens[rng() % std::size(kTokens)];
        const std::size_t length = token[0] == '\0' ? 1 : std::strlen(token);
        input.insert(input.begin() + static_cast<std::ptrdiff_t>(at), token, token + length);
        break;
      }
      case 4:
        if (!corpus.empty()) {  // splice in a piece of another input
          const Input& other = corpus[rng() % corpus.size()];
          if (!other.empty()) {
            const std::size_t from = rng() % other.size();
            const std::size_t n = 1 + rng() % (other.size() - from);
            input.insert(input.begin() + static_cast<std::ptrdiff_t>(at),
                         other.begin() + static_cast<std::ptrdiff_t>(from),
                         other.begin() + static_cast<std::ptrdiff_t>(from + n));
          }
        }
        break;
      case 5:
        if (!input.empty()) {  // replace a whole field (between separators) by a token
          auto separator = [](std::uint8_t c) {
            return c == ',' || c == '\n' || c == '=' || c == ' ' || c == ';';
          };
          std::size_t begin = at % input.size();
          std::size_t end = begin;
          while (begin > 0 && !separator(input[begin - 1])) {
            --begin;
          }
          while (end < input.size() && !separator(input[end])) {
            ++end;
          }
          const char* token = kTokens[rng() % std::size(kTokens)];
          const std::size_t length = token[0] == '\0' ? 1 : std::strlen(token);
          input.erase(input.begin() + static_cast<std::ptrdiff_t>(begin),
                      input.begin() + static_cast<std::ptrdiff_t>(end));
          input.insert(input.begin() + static_cast<std::ptrdiff_t>(begin), token, token + length);
        }
        break;
      default:
        if (!input.empty()) {  // truncate
          input.resize(at % input.size());
        }
    }
  }
  return input;
}

}  // namespace

int main(int argc, char** argv) {
  long iterations = 20000;
  std::uint64_t seed = 1;
  std::vector<Input> corpus;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--iterations" && a + 1 < argc) {
      iterations = std::strtol(argv[++a], nullptr, 10);
    } else if (arg == "--seed" && a + 1 < argc) {
      seed = std::strtoull(argv[++a], nullptr, 10);
    } else {
      std::error_code ec;
      for (const auto& entry : std::filesystem::directory_iterator(arg, ec)) {
        std::ifstream in(entry.path(), std::ios::binary);
        corpus.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      }
      if (ec) {
        std::fprintf(stderr, "fuzz: cannot read corpus %s: %s\n", arg.c_str(),
                     ec.message().c_str());
        return 2;
      }
    }
  }
  for (const Input& input : corpus) {
    LLVMFuzzerTestOneInput(input.data(), input.size());
  }
  std::mt19937_64 rng(seed);
  for (long i = 0; i < iterations; ++i) {
    const Input input = mutate(corpus, rng);
    LLVMFuzzerTestOneInput(input.data(), input.size());
  }
  std::printf("fuzz: %zu corpus inputs and %ld mutations ran without a fault\n", corpus.size(),
              iterations);
  return 0;
}
