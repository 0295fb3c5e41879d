// `tistsl train --nproc N`: the parent process starts N local ranks of the same command and
// waits for them.
//
// Each rank runs the parent's own command line (read from /proc/self/cmdline) without --nproc,
// plus `--world-size N --rank R --dist-store file:STORE`. The ranks inherit stdout (rank 0
// alone prints progress); their stderr is kept in a temporary file, so that a failure can be
// reported as one line. Linux only (POSIX processes, /proc). Not thread-safe.
#pragma once

#include <string>
#include <vector>

namespace tistsl::tools {

// This process's argv as the kernel recorded it; throws std::runtime_error when unreadable.
std::vector<std::string> own_command_line();

// `arguments` without "--nproc N" / "--nproc=N".
std::vector<std::string> without_nproc(const std::vector<std::string>& arguments);

// Runs `command` (argv; command[0] is the program, found on PATH when it has no '/') as ranks
// 0..nproc-1 with the distributed arguments appended, after removing a store left over at
// `store_path`. Returns when all exit with status 0. When one fails, kills the others and throws
// std::runtime_error("--nproc N: rank R failed (exit status S): LAST STDERR LINE"), naming the
// first rank seen failing. The ranks' stderr is copied to this process's stderr when they end.
void run_local_ranks(const std::vector<std::string>& command, int nproc,
                     const std::string& store_path);

}  // namespace tistsl::tools
