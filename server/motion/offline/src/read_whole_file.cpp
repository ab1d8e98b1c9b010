#include "mocap/motion/read_whole_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string_view>

#include "mocap/motion/parse_error.hpp"

namespace mocap::motion {
namespace {

std::string_view file_type_name(mode_t mode) noexcept {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

class Descriptor {
 public:
  explicit Descriptor(int fd) noexcept : fd_(fd) {}
  ~Descriptor() { ::close(fd_); }
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  int get() const noexcept { return fd_; }

 private:
  int fd_;
};

}  // namespace

std::string read_whole_file(const std::filesystem::path& path) {
  const auto fail = [&](const std::string& message) {
    throw ParseError({path.string(), 0, 0}, message);
  };
  const auto fail_errno = [&](const char* what, int error) {
    fail(std::string(what) + ": " + std::strerror(error));
  };
  const auto refuse_type = [&](mode_t mode) {
    fail("cannot read file: it is " + std::string(file_type_name(mode)) +
         "; clips and configs must be regular files");
  };
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer, forever.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) {
    const int error = errno;
    struct stat info {};
    // A Unix socket cannot be opened (ENXIO): say what it is rather than "no such device".
    if (error == ENXIO && ::stat(path.c_str(), &info) == 0 && !S_ISREG(info.st_mode))
      refuse_type(info.st_mode);
    fail_errno("cannot open file", error);
  }
  const Descriptor file(fd);
  struct stat info {};
  if (::fstat(file.get(), &info) != 0) fail_errno("cannot read file", errno);
  if (!S_ISREG(info.st_mode)) refuse_type(info.st_mode);

  std::string text;
  // One byte more than the size, so the read that finds the end needs no regrowth.
  text.resize(static_cast<std::size_t>(info.st_size) + 1);
  std::size_t length = 0;
  // Read to the end, not to st_size: the file may grow, and /proc files report size 0.
  for (;;) {
    if (length == text.size()) text.resize(text.size() < 65536 ? 65536 : text.size() * 2);
    const ssize_t n = ::read(file.get(), text.data() + length, text.size() - length);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_errno("cannot read file", errno);
    }
    if (n == 0) break;
    length += static_cast<std::size_t>(n);
  }
  text.resize(length);
  return text;
}

}  // namespace mocap::motion
