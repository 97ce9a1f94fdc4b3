// instamap: command-line front end. Commands are listed in one table.
#include <exception>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <iostream>
#include <string>

#include "args.hpp"
#include "commands.hpp"
#include "instamap/core/error.hpp"
#include "instamap/util/simd.hpp"

namespace {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const instamap::cli::ArgList&);
};

const Command kCommands[] = {
    {"demo", "synthesise the built-in scene, map it and evaluate the result", instamap::cli::cmdDemo},
    {"run", "track and map an RGB-D sequence", instamap::cli::cmdRun},
    {"synth", "render a synthetic RGB-D sequence with ground truth and predictions", instamap::cli::cmdSynth},
    {"eval", "evaluate results: 'eval ate', 'eval rpe', 'eval iou', 'eval recon'", instamap::cli::cmdEval},
    {"view", "write a run folder's viewer page: the map in 3D, instances, figures (one HTML file)", instamap::cli::cmdView},
    {"train-weight", "train the learned photometric weight on sequences with ground truth", instamap::cli::cmdTrainWeight},
};

void usage(std::ostream& os) {
  os << "usage: instamap <command> [arguments] [--help]\n\ninstance-aware semantic 3D mapping from RGB-D video\n\ncommands:\n";
  for (const auto& c : kCommands) {
    const std::string n = c.name;
    os << "  " << n << std::string(n.size() < 14 ? 14 - n.size() : 1, ' ') << c.summary << '\n';
  }
}

}  // namespace

int main(int argc, char** argv) {
#ifdef __GLIBC__
  // Per-frame image buffers are megabytes: keep freed ones in the heap instead
  // of returning them to the OS, so every frame does not page-fault them in again.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
  if (argc < 2) {
    usage(std::cerr);
    return 2;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    usage(std::cout);
    return 0;
  }
  const instamap::cli::ArgList args(argv + 2, argv + argc);
  for (const auto& c : kCommands) {
    if (name != c.name) continue;
    try {
      instamap::simd::enabled();  // a bad INSTAMAP_SIMD fails before any work
      return c.run(args);
    } catch (const instamap::cli::UsageError& e) {
      std::cerr << "instamap " << name << ": " << e.what() << '\n';
      return 2;
    } catch (const instamap::InputError& e) {
      std::cerr << "instamap " << name << ": error: " << e.what() << '\n';
      return 1;
    } catch (const std::exception& e) {
      std::cerr << "instamap " << name << ": error: " << e.what() << '\n';
      return 1;
    }
  }
  std::cerr << "instamap: unknown command '" << name << "' (see instamap --help)\n";
  return 2;
}
