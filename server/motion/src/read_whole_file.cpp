#include "read_whole_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "mocap/motion/parse_error.hpp"

namespace mocap::motion::detail {

std::string read_whole_file(const std::filesystem::path& path) {
  const auto fail = [&](const char* what) {
    throw ParseError({path.string(), 0, 0}, std::string(what) + ": " + std::strerror(errno));
  };
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ParseError({path.string(), 0, 0}, "cannot read file: it is a directory");
  }
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                             &std::fclose);
  if (!file) fail("cannot open file");
  std::string text;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec) text.resize(static_cast<std::size_t>(size));
  std::size_t length = std::fread(text.data(), 1, text.size(), file.get());
  // Keep reading in case the file grew (or file_size was unavailable, e.g. a pipe).
  char chunk[65536];
  for (std::size_t n; (n = std::fread(chunk, 1, sizeof chunk, file.get())) > 0;) {
    text.resize(length);
    text.append(chunk, n);
    length = text.size();
  }
  if (std::ferror(file.get())) fail("cannot read file");
  text.resize(length);
  return text;
}

}  // namespace mocap::motion::detail
