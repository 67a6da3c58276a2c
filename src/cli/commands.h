// The isocast subcommands. Each takes the tokens after its name, returns
// the exit status, and throws iscli::Error for anything that must end the
// program with "isocast: error: ..." and status 2.
#ifndef ISOCAST_CLI_COMMANDS_H
#define ISOCAST_CLI_COMMANDS_H

#include "args.h"

namespace iscli {

int run_render(Args &args, const char *argv0);
int run_bench(Args &args, const char *argv0);
int run_study(Args &args, const char *argv0);

extern const char *const kRenderHelp;
extern const char *const kBenchHelp;
extern const char *const kStudyHelp;

}  // namespace iscli

#endif
