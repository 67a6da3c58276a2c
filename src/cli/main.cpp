// isocast: the command-line front end of the isocast library.
//   isocast render ...   one image (PNG), depth (PFM) and statistics (JSON)
//   isocast bench ...    turntable timings per method
//   isocast study ...    speed against accuracy, scaling and memory
// Every error prints one line "isocast: error: ..." and exits with status 2.
#include <isocast.h>

#include <cstdio>
#include <cerrno>
#include <cstring>
#include <exception>
#include <new>
#include <string>

#include "args.h"
#include "cli_common.h"
#include "commands.h"
#include "error.h"

namespace {

const char *const kUsage =
    "usage: isocast <command> [options]\n"
    "\n"
    "Renders isosurfaces of CT/MR volumes by CPU ray casting.\n"
    "\n"
    "commands:\n"
    "  render VOLUME.raw[.gz] --dims X Y Z --type T --iso V [options]\n"
    "                  render one image (PNG), depth (PFM) and statistics (JSON)\n"
    "  bench [VOLUME] [options]\n"
    "                  turntable timings per method and intersection mode\n"
    "  study [options] the speed/accuracy trade over a grid of settings, scaling\n"
    "                  and memory, with CSV and charts (docs/results.md)\n"
    "  help [COMMAND]  this text, or a command's options\n"
    "  --version       the program's and the library's versions\n"
    "\n"
    "Run 'isocast help render', 'isocast help bench' or 'isocast help study' for the options.\n"
    "Errors print one line \"isocast: error: ...\" on stderr and exit with status 2.\n";

bool wants_help(int argc, char **argv, int first) {
  for (int i = first; i < argc; ++i)
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) return true;
  return false;
}

int fail(const std::string &message) {
  std::fflush(stdout);
  std::fprintf(stderr, "isocast: error: %s\n", iscli::one_line(message).c_str());
  return 2;
}

int dispatch(int argc, char **argv) {
  try {
    if (argc < 2) return fail("no command given (see isocast --help)");
    std::string cmd = argv[1];
    if (cmd == "--help" || cmd == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (cmd == "help") {
      std::string topic = argc > 2 ? argv[2] : "";
      if (topic.empty()) std::fputs(kUsage, stdout);
      else if (topic == "render") std::fputs(iscli::kRenderHelp, stdout);
      else if (topic == "bench") std::fputs(iscli::kBenchHelp, stdout);
      else if (topic == "study") std::fputs(iscli::kStudyHelp, stdout);
      else return fail("no help for unknown command '" + topic + "'");
      return 0;
    }
    if (cmd == "--version" || cmd == "version") {
      std::printf("isocast %s (library %s)\n", ISC_VERSION_STRING, isc_version_string());
      return 0;
    }
    if (isc_version_number() / 10000 != ISC_VERSION_NUMBER / 10000)
      return fail(std::string("library version ") + isc_version_string() +
                  " does not match the header's " + ISC_VERSION_STRING);
    if (cmd == "render") {
      if (wants_help(argc, argv, 2)) {
        std::fputs(iscli::kRenderHelp, stdout);
        return 0;
      }
      iscli::Args args(argc, argv, 2);
      return iscli::run_render(args, argv[0]);
    }
    if (cmd == "bench") {
      if (wants_help(argc, argv, 2)) {
        std::fputs(iscli::kBenchHelp, stdout);
        return 0;
      }
      iscli::Args args(argc, argv, 2);
      return iscli::run_bench(args, argv[0]);
    }
    if (cmd == "study") {
      if (wants_help(argc, argv, 2)) {
        std::fputs(iscli::kStudyHelp, stdout);
        return 0;
      }
      iscli::Args args(argc, argv, 2);
      return iscli::run_study(args, argv[0]);
    }
    return fail("unknown command '" + cmd +
                "' (expected render, bench or study; see isocast --help)");
  } catch (const iscli::Error &e) {
    return fail(e.what());
  } catch (const std::bad_alloc &) {
    return fail("out of memory");
  } catch (const std::exception &e) {
    return fail(std::string("unexpected failure: ") + e.what());
  }
}

}  // namespace

int main(int argc, char **argv) {
  const int rc = dispatch(argc, argv);
  // What went to stdout (a pick's JSON, the summary, help) is the
  // command's output too: losing it (a full disk, a closed pipe) fails it.
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    const int saved = errno;
    std::fprintf(stderr, "isocast: error: cannot write the standard output: %s\n",
                 std::strerror(saved));
    return 2;
  }
  return rc;
}
