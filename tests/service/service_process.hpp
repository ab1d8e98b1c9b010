#pragma once
// mocapd run the way systemd runs it: with NOTIFY_SOCKET naming a Unix datagram socket the test
// reads (NotifySocket), WATCHDOG_USEC / WATCHDOG_PID, and stderr going to a file whose
// device:inode JOURNAL_STREAM may name. The messages the daemon sends are kept in order.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace mocap::test {

inline std::filesystem::path make_service_temp_dir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "mocapd-service-XXXXXX").string();
  if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed for " + pattern);
  return pattern;
}

inline std::string read_file_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

inline std::uint64_t monotonic_us() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1'000'000u +
         static_cast<std::uint64_t>(now.tv_nsec) / 1'000u;
}

// One sd_notify datagram: "KEY=VALUE" assignments, one per line.
struct Notification {
  std::map<std::string, std::string> fields;
  std::string text;
  std::chrono::steady_clock::time_point received;

  bool has(const std::string& key) const { return fields.count(key) > 0; }
  std::string get(const std::string& key) const {
    const auto found = fields.find(key);
    return found == fields.end() ? std::string() : found->second;
  }
};

// The service manager's end of NOTIFY_SOCKET.
class NotifySocket {
 public:
  explicit NotifySocket(std::filesystem::path path) : path_(std::move(path)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (path_.string().size() >= sizeof address.sun_path)
      throw std::runtime_error("notify socket path too long: " + path_.string());
    std::strncpy(address.sun_path, path_.c_str(), sizeof address.sun_path - 1);
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0)
      throw std::runtime_error("cannot bind notify socket " + path_.string() + ": " +
                               std::strerror(errno));
  }
  ~NotifySocket() {
    if (fd_ >= 0) ::close(fd_);
    ::unlink(path_.c_str());
  }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // Every datagram received so far, oldest first.
  const std::vector<Notification>& received() const { return received_; }

  // The next datagram within `timeout`, or nullopt.
  std::optional<Notification> next(std::chrono::milliseconds timeout) {
    pollfd ready{fd_, POLLIN, 0};
    if (::poll(&ready, 1, static_cast<int>(timeout.count())) <= 0) return std::nullopt;
    char buffer[4096];
    const ssize_t size = ::recv(fd_, buffer, sizeof buffer, 0);
    if (size < 0) return std::nullopt;
    Notification notification;
    notification.text.assign(buffer, static_cast<std::size_t>(size));
    notification.received = std::chrono::steady_clock::now();
    std::istringstream lines(notification.text);
    for (std::string line; std::getline(lines, line);) {
      const std::size_t equals = line.find('=');
      if (equals != std::string::npos)
        notification.fields[line.substr(0, equals)] = line.substr(equals + 1);
    }
    received_.push_back(notification);
    return notification;
  }

  // Reads datagrams until one carries `key` (skipping others, e.g. WATCHDOG=1 pings).
  Notification wait_for(const std::string& key,
                        std::chrono::milliseconds timeout = std::chrono::seconds(15)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      if (auto notification = next(left); notification && notification->has(key))
        return *notification;
    }
    throw std::runtime_error("no " + key + " notification within " +
                             std::to_string(timeout.count()) + " ms; received:" + history());
  }

  std::string history() const {
    std::string text;
    for (const Notification& notification : received_) text += "\n  [" + notification.text + "]";
    return text.empty() ? " nothing" : text;
  }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::vector<Notification> received_;
};

struct ServiceLaunch {
  std::vector<std::string> args{};                       // after the mocapd path
  std::map<std::string, std::string> environment{};      // set in the child
  bool watchdog_pid_is_child = false;                    // WATCHDOG_PID = the daemon's own pid
  bool journal_stream_is_stderr = false;                 // JOURNAL_STREAM = stderr's dev:inode
  std::optional<std::filesystem::path> other_journal{};  // JOURNAL_STREAM = this file's dev:inode
};

// A mocapd child with stdout and stderr in files of its own temporary folder.
class ServiceProcess {
 public:
  ServiceProcess(const std::string& mocapd, ServiceLaunch launch) : dir_(make_service_temp_dir()) {
    const int error_fd =
        ::open((dir_ / "stderr").c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (error_fd < 0) throw std::runtime_error("cannot create the daemon's stderr file");
    if (launch.journal_stream_is_stderr)
      launch.environment["JOURNAL_STREAM"] = device_inode(error_fd);
    if (launch.other_journal) {
      const int other = ::open(launch.other_journal->c_str(), O_RDONLY | O_CLOEXEC);
      if (other < 0) throw std::runtime_error("cannot open " + launch.other_journal->string());
      launch.environment["JOURNAL_STREAM"] = device_inode(other);
      ::close(other);
    }
    std::vector<std::string> argv{mocapd};
    argv.insert(argv.end(), launch.args.begin(), launch.args.end());
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      // Dies with the test process, so a crashed or timed-out test leaves no daemon behind.
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      ::dup2(error_fd, STDERR_FILENO);
      ::dup2(error_fd, STDOUT_FILENO);
      for (const auto& [name, value] : launch.environment) ::setenv(name.c_str(), value.c_str(), 1);
      if (launch.watchdog_pid_is_child)
        ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
      std::vector<char*> pointers;
      for (std::string& arg : argv) pointers.push_back(arg.data());
      pointers.push_back(nullptr);
      ::execv(pointers[0], pointers.data());
      ::_exit(127);
    }
    ::close(error_fd);
  }
  ~ServiceProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  ServiceProcess(const ServiceProcess&) = delete;
  ServiceProcess& operator=(const ServiceProcess&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  pid_t pid() const { return pid_; }
  void signal(int number) const { ::kill(pid_, number); }
  std::string log() const { return read_file_text(dir_ / "stderr"); }

  // Waits for the file `path` to hold a line; its lines, or throws when the daemon exits or
  // the time is up.
  std::vector<std::string> wait_for_lines(const std::filesystem::path& path,
                                          std::chrono::seconds timeout = std::chrono::seconds(15)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      std::vector<std::string> lines;
      std::istringstream text(read_file_text(path));
      for (std::string line; std::getline(text, line);)
        if (!line.empty()) lines.push_back(line);
      if (!lines.empty()) return lines;
      if (exited()) throw std::runtime_error("mocapd exited early; its log:\n" + log());
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    throw std::runtime_error("mocapd wrote nothing to " + path.string() + "; its log:\n" + log());
  }

  // The exit status, or -1 on timeout or death by a signal.
  int wait_exit(std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (exited()) return exit_status_;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }

 private:
  static std::string device_inode(int fd) {
    struct stat file {};
    if (::fstat(fd, &file) != 0) throw std::runtime_error("fstat failed");
    return std::to_string(static_cast<unsigned long long>(file.st_dev)) + ":" +
           std::to_string(static_cast<unsigned long long>(file.st_ino));
  }

  bool exited() {
    if (pid_ <= 0) return true;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) != pid_) return false;
    pid_ = -1;
    exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return true;
  }

  std::filesystem::path dir_;
  pid_t pid_ = -1;
  int exit_status_ = -1;
};

}  // namespace mocap::test
