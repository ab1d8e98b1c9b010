#include "external_tool.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace mocap::cli {

std::optional<std::filesystem::path> find_on_path(std::string_view name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return std::nullopt;
  const std::string_view dirs(path);
  std::size_t begin = 0;
  while (begin <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', begin), dirs.size());
    // An empty PATH entry means the current directory.
    const std::filesystem::path dir(end == begin ? std::string(".")
                                                 : std::string(dirs.substr(begin, end - begin)));
    const std::filesystem::path candidate = dir / name;
    if (::access(candidate.c_str(), X_OK) == 0 && !std::filesystem::is_directory(candidate))
      return candidate;
    begin = end + 1;
  }
  return std::nullopt;
}

ToolResult run_tool(const std::filesystem::path& program, const std::vector<std::string>& args,
                    const std::filesystem::path& directory) {
  std::vector<std::string> storage{program.string()};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& arg : storage) argv.push_back(arg.data());
  argv.push_back(nullptr);

  const pid_t pid = ::fork();
  if (pid < 0) return {false, std::string("cannot start: ") + std::strerror(errno)};
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    if (::chdir(directory.c_str()) != 0) ::_exit(126);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return {false, std::string("cannot wait: ") + std::strerror(errno)};
  if (WIFEXITED(status)) {
    const int code = WEXITSTATUS(status);
    if (code == 0) return {true, {}};
    if (code == 126) return {false, "cannot enter " + directory.string()};
    if (code == 127) return {false, "cannot execute " + program.string()};
    return {false, "exited with status " + std::to_string(code)};
  }
  if (WIFSIGNALED(status)) return {false, "killed by signal " + std::to_string(WTERMSIG(status))};
  return {false, "ended abnormally"};
}

}  // namespace mocap::cli
