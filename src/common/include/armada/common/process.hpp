#pragma once

// Child processes of armada commands (doctor's publisher, the demo's fleet,
// benchmark peers): started with an empty signal mask, so that a child never
// inherits blocked SIGINT/SIGTERM from whoever started its parent.

#include <sys/types.h>

#include <string>
#include <vector>

#include "armada/common/result.hpp"

namespace armada {

// Starts `program` with `args` (argv[1..]) and this process's environment;
// with a log file, its stdout and stderr go there (appended).
Result<pid_t> spawn_process(const std::string& program, const std::vector<std::string>& args,
                            const std::string& log_file = "");

// The running executable, for commands that start copies of themselves.
std::string self_executable();

// Runs this executable with `args` to completion, its output appended to
// `log_file`; an Error naming the command and the log unless it exits 0.
Result<void> run_self(const std::vector<std::string>& args, const std::string& log_file);

// SIGTERM, then waits for the child; returns its exit code (128 + signal when killed).
int terminate_and_wait(pid_t pid);

}  // namespace armada
