#include "service_log.hpp"

#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string_view>

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace mocap::daemon {
namespace {

// stderr lines for journald: "<N>message", every line of a multi-line message prefixed (the
// journal files each line as an entry of its own, at the default priority when unprefixed).
class JournalStreamSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  JournalStreamSink() {
    set_formatter_(std::make_unique<spdlog::pattern_formatter>(
        "%v", spdlog::pattern_time_type::local, std::string()));
  }

 protected:
  void sink_it_(const spdlog::details::log_msg& message) override {
    spdlog::memory_buf_t formatted;
    formatter_->format(message, formatted);
    char prefix[8];
    const int prefix_size =
        std::snprintf(prefix, sizeof prefix, "<%d>", syslog_priority(message.level));
    std::string out;
    std::string_view rest(formatted.data(), formatted.size());
    do {
      const std::size_t end = rest.find('\n');
      out.append(prefix, static_cast<std::size_t>(prefix_size));
      out.append(rest.substr(0, end));
      out.push_back('\n');
      rest = end == std::string_view::npos ? std::string_view() : rest.substr(end + 1);
    } while (!rest.empty());
    write_all(out);
  }

  void flush_() override {}

 private:
  // One write(2) per message where it fits, so lines of concurrent messages never interleave;
  // a failing stderr (journald gone) drops the message, as logging must never stop the daemon.
  static void write_all(std::string_view text) {
    while (!text.empty()) {
      const ssize_t written = ::write(STDERR_FILENO, text.data(), text.size());
      if (written < 0 && errno == EINTR) continue;
      if (written <= 0) return;
      text.remove_prefix(static_cast<std::size_t>(written));
    }
  }
};

bool parse_decimal(std::string_view text, unsigned long long& value) {
  if (text.empty()) return false;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  return error == std::errc() && end == text.data() + text.size();
}

}  // namespace

bool names_journal_stream(const char* journal_stream, const struct stat& file) noexcept {
  if (journal_stream == nullptr) return false;
  const std::string_view text(journal_stream);
  const std::size_t colon = text.find(':');
  unsigned long long device = 0;
  unsigned long long inode = 0;
  if (colon == std::string_view::npos || !parse_decimal(text.substr(0, colon), device) ||
      !parse_decimal(text.substr(colon + 1), inode))
    return false;
  return device == static_cast<unsigned long long>(file.st_dev) &&
         inode == static_cast<unsigned long long>(file.st_ino);
}

int syslog_priority(spdlog::level::level_enum level) noexcept {
  switch (level) {
    case spdlog::level::critical:
      return 2;  // LOG_CRIT
    case spdlog::level::err:
      return 3;  // LOG_ERR
    case spdlog::level::warn:
      return 4;  // LOG_WARNING
    case spdlog::level::info:
      return 6;  // LOG_INFO
    default:
      return 7;  // LOG_DEBUG: debug, trace
  }
}

std::shared_ptr<spdlog::logger> make_daemon_logger(const std::string& name) {
  struct stat error_output {};
  const bool journal = ::fstat(STDERR_FILENO, &error_output) == 0 &&
                       names_journal_stream(std::getenv("JOURNAL_STREAM"), error_output);
  if (!journal) return spdlog::stderr_color_mt(name);
  auto logger = std::make_shared<spdlog::logger>(name, std::make_shared<JournalStreamSink>());
  spdlog::register_logger(logger);
  return logger;
}

}  // namespace mocap::daemon
