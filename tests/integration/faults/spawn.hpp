// Runs `unstack` as a child process the test can watch and signal (stdout and stderr to files), for
// the fault and soak tests. Every wait has a timeout; a child still running at the end is killed.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "test_support.hpp"

extern char** environ;

namespace unstack::testing {

class Child {
 public:
  /// Starts `exe args...` with stdout to `out` and stderr to `err`; `env` entries (NAME=VALUE) are
  /// added to this process's environment.
  Child(const std::string& exe, const std::vector<std::string>& args, const std::filesystem::path& out,
        const std::filesystem::path& err, const std::vector<std::string>& env = {}) {
    std::vector<std::string> argv_s{exe};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    // The given entries replace this process's entries of the same name: the dynamic loader reads
    // the last LD_LIBRARY_PATH of the block, getenv the first, so a name must appear once.
    std::vector<std::string> env_s(env);
    for (char** e = environ; *e != nullptr; ++e) {
      const std::string_view entry(*e);
      const auto eq = entry.find('=');
      const auto name = entry.substr(0, eq == std::string_view::npos ? entry.size() : eq + 1);  // "NAME="
      const bool replaced =
          eq != std::string_view::npos &&
          std::any_of(env.begin(), env.end(), [&](const std::string& x) { return x.rfind(name, 0) == 0; });
      if (!replaced) env_s.emplace_back(entry);
    }
    std::vector<char*> envp;
    for (auto& e : env_s) envp.push_back(e.data());
    envp.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (posix_spawn(&pid_, exe.c_str(), &fa, nullptr, argv.data(), envp.data()) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Child() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] bool running() const { return pid_ > 0 && !done_; }
  void signal(int sig) const {
    if (running()) ::kill(pid_, sig);
  }

  /// Waits at most `timeout_s` (times time_scale()) for the exit; the exit code, 128 + signal if
  /// killed by one, or -1 on timeout (the child is then killed).
  int wait(double timeout_s) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(scaled(timeout_s));
    while (running()) {
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        done_ = true;
        code_ = WIFEXITED(st) ? WEXITSTATUS(st) : WIFSIGNALED(st) ? 128 + WTERMSIG(st) : -1;
        break;
      }
      if (std::chrono::steady_clock::now() > until) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &st, 0);
        done_ = true;
        code_ = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return code_;
  }

  /// Polls `ready` every 50 ms for at most `timeout_s` (times time_scale()) while the child runs;
  /// false on timeout or when the child ended first.
  bool wait_until(const std::function<bool()>& ready, double timeout_s) const {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(scaled(timeout_s));
    while (std::chrono::steady_clock::now() < until) {
      if (ready()) return true;
      // Has the child ended? waitid with WNOWAIT leaves it waitable for wait(). (waitpid does not
      // take WNOWAIT: it failed with EINVAL, so a child that exited early was waited for until
      // the timeout.)
      siginfo_t info{};
      if (::waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOHANG | WNOWAIT) == 0 &&
          info.si_pid == pid_) {
        return ready();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

  /// VmRSS and VmHWM of the running child in KiB (0 when gone).
  [[nodiscard]] std::pair<long, long> rss_kib() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    long rss = 0, hwm = 0;
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("VmRSS:", 0) == 0) rss = std::stol(line.substr(6));
      if (line.rfind("VmHWM:", 0) == 0) hwm = std::stol(line.substr(6));
    }
    return {rss, hwm};
  }

 private:
  pid_t pid_ = -1;
  bool done_ = false;
  int code_ = -1;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Complete lines of a file (a last line without its newline is returned in `partial`).
inline std::vector<std::string> lines_of(const std::string& text, std::string* partial = nullptr) {
  std::vector<std::string> v;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) {
      if (partial != nullptr) *partial = text.substr(pos);
      break;
    }
    v.push_back(text.substr(pos, eol - pos));
    pos = eol + 1;
  }
  return v;
}

inline std::size_t count_lines(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::size_t n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

}  // namespace unstack::testing
