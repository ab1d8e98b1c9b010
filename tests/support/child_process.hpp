#pragma once
// Running the project's binaries from tests: one-shot commands with captured output, and a
// mocapd kept alive on an ephemeral port for the duration of a test suite.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace mocap::test {

inline std::filesystem::path make_temp_dir(const std::string& prefix) {
  std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "XXXXXX")).string();
  if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed for " + pattern);
  return pattern;
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// fork + execv with stdout/stderr redirected to files; returns the pid.
inline pid_t spawn(const std::vector<std::string>& argv, const std::filesystem::path& out,
                   const std::filesystem::path& err) {
  std::vector<char*> args;
  for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    if (!std::freopen(out.c_str(), "w", stdout) || !std::freopen(err.c_str(), "w", stderr))
      ::_exit(126);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  return pid;
}

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline CommandResult run_command(const std::vector<std::string>& argv) {
  const std::filesystem::path dir = make_temp_dir("mocap-client-cmd-");
  const pid_t pid = spawn(argv, dir / "out", dir / "err");
  int status = 0;
  ::waitpid(pid, &status, 0);
  CommandResult result{WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status),
                       read_text(dir / "out"), read_text(dir / "err")};
  std::filesystem::remove_all(dir);
  return result;
}

// mocapd --listen 127.0.0.1:0 --port-file F [args]; address() is the endpoint it bound.
class Daemon {
 public:
  Daemon(const std::string& mocapd, const std::vector<std::string>& extra_args)
      : dir_(make_temp_dir("mocap-client-daemon-")) {
    std::vector<std::string> argv{
        mocapd,        "--listen", "127.0.0.1:0", "--port-file", (dir_ / "port").string(),
        "--log-level", "warn"};
    argv.insert(argv.end(), extra_args.begin(), extra_args.end());
    pid_ = spawn(argv, dir_ / "log", dir_ / "log.err");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!std::filesystem::exists(dir_ / "port")) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("mocapd exited during startup: " + read_text(dir_ / "log.err"));
      }
      if (std::chrono::steady_clock::now() > deadline)
        throw std::runtime_error("mocapd wrote no port file within 20 s");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::istringstream lines(read_text(dir_ / "port"));
    for (std::string line; lines >> line;) endpoints_.push_back(line);
    if (endpoints_.empty()) throw std::runtime_error("mocapd wrote an empty port file");
  }
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;
  ~Daemon() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    std::filesystem::remove_all(dir_);
  }

  // The first bound endpoint (the TCP one), and all of them in --listen order.
  const std::string& address() const noexcept { return endpoints_.front(); }
  const std::vector<std::string>& endpoints() const noexcept { return endpoints_; }
  const std::filesystem::path& dir() const noexcept { return dir_; }
  std::string log() const { return read_text(dir_ / "log.err"); }

 private:
  std::filesystem::path dir_;
  pid_t pid_ = -1;
  std::vector<std::string> endpoints_;
};

}  // namespace mocap::test
