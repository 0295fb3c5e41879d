#include "tools/cli/train_launcher.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace tistsl::tools {

namespace {

namespace fs = std::filesystem;

// One started rank: its process and the file that holds its stderr.
struct Rank {
  pid_t pid = -1;
  std::string error_file;
  bool running = false;
};

std::string temporary_error_file(int rank) {
  std::string name =
      (fs::temp_directory_path() / ("tistsl-rank" + std::to_string(rank) + "-XXXXXX")).string();
  const int fd = mkstemp(name.data());
  if (fd < 0) throw std::runtime_error("--nproc: cannot create a temporary file in /tmp");
  close(fd);
  return name;
}

Rank start_rank(const std::vector<std::string>& command, int rank, int nproc,
                const std::string& store_path) {
  std::vector<std::string> arguments = command;
  for (const std::string& extra :
       {std::string("--world-size"), std::to_string(nproc), std::string("--rank"),
        std::to_string(rank), std::string("--dist-store"), "file:" + store_path}) {
    arguments.push_back(extra);
  }
  std::vector<char*> argv;
  for (std::string& argument : arguments) argv.push_back(argument.data());
  argv.push_back(nullptr);
  Rank started;
  started.error_file = temporary_error_file(rank);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, started.error_file.c_str(),
                                   O_WRONLY | O_TRUNC, 0);
  const int error = posix_spawnp(&started.pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (error != 0) {
    throw std::runtime_error("--nproc: cannot start rank " + std::to_string(rank) + " ('" +
                             command[0] + "')");
  }
  started.running = true;
  return started;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The last non-empty line of a rank's stderr, without main's "error: " prefix.
std::string last_line(const std::string& text) {
  std::istringstream in(text);
  std::string last;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) last = line;
  }
  return last.rfind("error: ", 0) == 0 ? last.substr(7) : last;
}

std::string describe_status(int status) {
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  return "exit status " + std::to_string(WEXITSTATUS(status));
}

// Waits for every rank; returns the index of the first that failed (and its status), or -1.
int wait_for_ranks(std::vector<Rank>& ranks, int& failed_status) {
  for (std::size_t left = ranks.size(); left > 0; --left) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) throw std::runtime_error("--nproc: waiting for the ranks failed");
    for (std::size_t r = 0; r < ranks.size(); ++r) {
      if (ranks[r].pid != pid) continue;
      ranks[r].running = false;
      if (status != 0) {
        failed_status = status;
        return static_cast<int>(r);
      }
    }
  }
  return -1;
}

void stop_ranks(std::vector<Rank>& ranks) {
  for (Rank& rank : ranks) {
    if (!rank.running) continue;
    kill(rank.pid, SIGKILL);
    waitpid(rank.pid, nullptr, 0);
    rank.running = false;
  }
}

}  // namespace

std::vector<std::string> own_command_line() {
  const std::string text = read_file("/proc/self/cmdline");
  if (text.empty()) throw std::runtime_error("--nproc: cannot read /proc/self/cmdline");
  std::vector<std::string> arguments;
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\0', begin);
    arguments.push_back(text.substr(begin, end - begin));
    begin = end == std::string::npos ? text.size() : end + 1;
  }
  // The program itself, so that the ranks run this very binary wherever argv[0] points.
  arguments[0] = fs::read_symlink("/proc/self/exe").string();
  return arguments;
}

std::vector<std::string> without_nproc(const std::vector<std::string>& arguments) {
  std::vector<std::string> kept;
  for (std::size_t i = 0; i < arguments.size(); ++i) {
    if (arguments[i] == "--nproc") {
      ++i;  // and its value
    } else if (arguments[i].rfind("--nproc=", 0) != 0) {
      kept.push_back(arguments[i]);
    }
  }
  return kept;
}

void run_local_ranks(const std::vector<std::string>& command, int nproc,
                     const std::string& store_path) {
  if (nproc < 1) throw std::invalid_argument("--nproc must be >= 1, got " + std::to_string(nproc));
  if (command.empty()) throw std::invalid_argument("--nproc: no command to run");
  std::error_code error;
  fs::remove(store_path, error);  // a store left by a killed run would confuse the rendezvous
  std::vector<Rank> ranks;
  try {
    for (int r = 0; r < nproc; ++r) ranks.push_back(start_rank(command, r, nproc, store_path));
  } catch (...) {
    stop_ranks(ranks);
    throw;
  }
  int status = 0;
  const int failed = wait_for_ranks(ranks, status);
  stop_ranks(ranks);
  std::string failure;
  for (std::size_t r = 0; r < ranks.size(); ++r) {
    const std::string text = read_file(ranks[r].error_file);
    fs::remove(ranks[r].error_file, error);
    if (static_cast<int>(r) == failed) failure = last_line(text);
    if (failed < 0) std::cerr << text;  // warnings; after a failure only its line matters
  }
  fs::remove(store_path, error);
  if (failed >= 0) {
    throw std::runtime_error("--nproc " + std::to_string(nproc) + ": rank " +
                             std::to_string(failed) + " failed (" + describe_status(status) + ")" +
                             (failure.empty() ? "" : ": " + failure) +
                             "; the other ranks were stopped");
  }
}

}  // namespace tistsl::tools
