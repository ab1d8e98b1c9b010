#pragma once
// mocapd as a child with what DaemonProcess does not offer: a file size limit (RLIMIT_FSIZE, with
// SIGXFSZ ignored so a write past it fails with EFBIG, the way a full disk fails it with ENOSPC,
// and no root is needed) and its stderr captured, to check what it reports.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "daemon_harness.hpp"

namespace mocap::test {

class LimitedDaemon {
 public:
  // Runs mocapd ARGS --port-file DIR/endpoints --log-level warn; `file_size_limit` bytes per
  // file when given.
  LimitedDaemon(std::vector<std::string> args, std::optional<rlim_t> file_size_limit)
      : dir_(make_temp_dir()), port_file_(dir_ / "endpoints") {
    args.insert(args.begin(),
                {MOCAPD_PATH, "--port-file", port_file_.string(), "--log-level", "warn"});
    int pipe_fds[2];
    if (::pipe2(pipe_fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      ::dup2(pipe_fds[1], STDERR_FILENO);  // dup2 clears O_CLOEXEC on the copy
      if (file_size_limit) {
        // An ignored signal stays ignored across exec: writes past the limit fail with EFBIG.
        ::signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{*file_size_limit, *file_size_limit};
        if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(126);
      }
      std::vector<char*> argv;
      for (std::string& arg : args) argv.push_back(arg.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(pipe_fds[1]);
    stderr_fd_ = pipe_fds[0];
    reader_ = std::thread([this] { read_stderr(); });
  }

  ~LimitedDaemon() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (reader_.joinable()) reader_.join();  // EOF once the child is gone
    ::close(stderr_fd_);
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  LimitedDaemon(const LimitedDaemon&) = delete;
  LimitedDaemon& operator=(const LimitedDaemon&) = delete;

  // The endpoints once the port file lists them; empty if mocapd exited first or `timeout`
  // passed.
  std::vector<std::string> endpoints(std::chrono::milliseconds timeout = std::chrono::seconds(15)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline && running()) {
      std::ifstream in(port_file_);
      std::vector<std::string> found;
      for (std::string line; std::getline(in, line);)
        if (!line.empty()) found.push_back(line);
      if (!found.empty()) return found;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return {};
  }

  // The exit status once mocapd exits within `timeout`; -1 on timeout or death by a signal.
  int wait_exit(std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (!running()) return exit_code_;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }

  void signal(int number) const {
    if (pid_ > 0) ::kill(pid_, number);
  }
  std::string stderr_text() {
    std::lock_guard lock(mutex_);
    return stderr_;
  }
  const std::filesystem::path& dir() const { return dir_; }
  const std::filesystem::path& port_file() const { return port_file_; }

 private:
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) != pid_) return true;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    pid_ = -1;
    // The child is gone, so its stderr reaches EOF: take everything it wrote before the caller
    // reads stderr_text(), or a slow reader thread would lose the last words.
    if (reader_.joinable()) reader_.join();
    return false;
  }

  void read_stderr() {
    char buffer[4096];
    for (;;) {
      const ssize_t n = ::read(stderr_fd_, buffer, sizeof buffer);
      if (n <= 0) return;
      std::lock_guard lock(mutex_);
      stderr_.append(buffer, static_cast<std::size_t>(n));
    }
  }

  std::filesystem::path dir_;
  std::filesystem::path port_file_;
  pid_t pid_ = -1;
  int exit_code_ = -1;
  int stderr_fd_ = -1;
  std::thread reader_;
  std::mutex mutex_;
  std::string stderr_;
};

}  // namespace mocap::test
