#pragma once
// The drillsim command line: run / check / schema / --help / --version.
#include <iosfwd>
#include <string>
#include <vector>

namespace drillsim::app {

/// Process exit codes of drillsim.
inline constexpr int kExitOk = 0;           ///< success
inline constexpr int kExitRunFailed = 1;    ///< the run failed (integrator gave up, I/O, ...)
inline constexpr int kExitBadInput = 2;     ///< bad command line, case file or output directory
inline constexpr int kExitInterrupted = 130;  ///< SIGINT (Ctrl-C): partial results kept, marked so
inline constexpr int kExitTerminated = 143;   ///< SIGTERM (128 + 15): handled like SIGINT

/// What main() calls: argv[0] is the program name. Returns the exit code.
int cli_main(int argc, char** argv);
/// The same with the arguments after the program name and explicit streams (tests). Progress
/// lines go to the process's stderr (only when it is a terminal and --quiet is not given).
int cli_main(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

std::string usage_text();  ///< the --help text
/// The help of one command (run, check, show, plot, schema); usage_text() for others.
std::string command_help(const std::string& cmd);

}  // namespace drillsim::app
