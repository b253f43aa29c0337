// `p2cws serve` as a child process for the service tests (the binary's path in P2CWS_BIN, set
// by CTest): stdout and stderr into CONFIG.out / CONFIG.err, a signal and the exit status.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace p2cws::testing {

struct ServeProcess {
  pid_t pid = -1;
  std::string out_path, err_path;
  ~ServeProcess() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  }
  // `tag` tells the output files of two processes of one config apart.
  void Start(const std::string& config, const std::vector<std::string>& env = {},
             const std::string& run_for_s = "60", const std::string& tag = "") {
    out_path = config + tag + ".out";
    err_path = config + tag + ".err";
    pid = fork();
    if (pid == 0) {
      for (const auto& e : env) putenv(const_cast<char*>(e.c_str()));
      freopen(out_path.c_str(), "w", stdout);
      freopen(err_path.c_str(), "w", stderr);
      execl(std::getenv("P2CWS_BIN"), "p2cws", "serve", "--config", config.c_str(), "--run-for",
            run_for_s.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  // Sends `sig` (0: none) and waits: the exit status, or -signal when killed by one.
  int Signal(int sig) {
    if (sig != 0) kill(pid, sig);
    int st = 0;
    waitpid(pid, &st, 0);
    pid = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
  }
};

}  // namespace p2cws::testing
