#include "server.hpp"

#include <csignal>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <asio/post.hpp>

#include "session.hpp"

namespace mocap::daemon {

std::vector<ClipSpec> ClipSource::resolve() const {
  std::vector<ClipSpec> specs;
  if (config_file) specs = load_config_file(*config_file).clips;
  merge_clips(specs, flag_clips);
  return specs;
}

Server::Server(asio::io_context& io, ServerOptions options)
    : io_(io),
      options_(std::move(options)),
      clips_(build_clip_set(options_.config.clips)),
      streams_(stats_,
               StreamEngineOptions{
                   .threads = options_.config.stream_threads,
                   .realtime_priority = static_cast<int>(options_.config.stream_realtime_priority),
                   .bulk_realtime_priority =
                       static_cast<int>(options_.config.stream_bulk_realtime_priority),
                   .standby_delay = std::chrono::microseconds(options_.config.stream_standby_us),
                   .spin = std::chrono::microseconds(options_.config.stream_spin_us)}),
      workers_(options_.config.worker_threads),
      signals_(io, SIGINT, SIGTERM, SIGHUP),
      started_at_(std::chrono::steady_clock::now()) {
  if (options_.config.rig) {
    rig_ = std::make_unique<RigDriver>(*options_.config.rig, clips_);
    const std::string& name = options_.config.rig->estop_signal;
    estop_signal_ = name == "SIGUSR1" ? SIGUSR1 : name == "SIGUSR2" ? SIGUSR2 : 0;
    if (estop_signal_ != 0) signals_.add(estop_signal_);
  }
}

Server::~Server() { join_workers(); }

std::vector<std::string> Server::start() {
  std::vector<std::string> endpoints;
  for (const std::string& text : options_.config.listen) {
    auto listener = std::make_unique<Listener>(
        io_, parse_endpoint(text),
        [this](StreamSocket socket, bool is_tcp) { on_accept(std::move(socket), is_tcp); });
    endpoints.push_back(listener->bound());
    listeners_.push_back(std::move(listener));
  }
  if (rig_) rig_->start();
  streams_.start();
  if (options_.port_file) write_port_file(endpoints);
  for (auto& listener : listeners_) listener->start();
  wait_for_signal();

  spdlog::info("{} listening on {}", kServerName, fmt::join(endpoints, ", "));
  for (const auto& clip : clips_.load()->clips())
    spdlog::info("clip \"{}\": {} bones, {} frames at {} fps ({:.3f} s)", clip->name,
                 clip->skeleton.bone_count(), clip->raw.frame_count(), clip->raw.fps(),
                 clip->raw.duration());
  return endpoints;
}

void Server::write_port_file(const std::vector<std::string>& endpoints) const {
  // Written aside and renamed so a test polling for the file never reads half of it.
  const std::filesystem::path path = *options_.port_file;
  const std::filesystem::path temporary = path.string() + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    for (const std::string& endpoint : endpoints) out << endpoint << '\n';
    if (!out) throw std::runtime_error(fmt::format("--port-file {}: cannot write", path.string()));
  }
  std::filesystem::rename(temporary, path);
}

void Server::wait_for_signal() {
  signals_.async_wait([this](const asio::error_code& ec, int signal_number) {
    if (ec) return;
    if (estop_signal_ != 0 && signal_number == estop_signal_) {
      if (rig_) rig_->estop();
      spdlog::warn("{}: rig e-stop", signal_number == SIGUSR1 ? "SIGUSR1" : "SIGUSR2");
      wait_for_signal();
      return;
    }
    if (signal_number == SIGHUP) {
      spdlog::info("SIGHUP: reloading clips");
      reload([](std::optional<std::string>, std::size_t) {});
      wait_for_signal();
      return;
    }
    spdlog::info("{}: shutting down", signal_number == SIGINT ? "SIGINT" : "SIGTERM");
    shutdown();
  });
}

void Server::shutdown() {
  if (stopping_) return;
  stopping_ = true;
  for (auto& listener : listeners_) listener->stop();
  asio::error_code ignored;
  signals_.cancel(ignored);
  if (rig_) rig_->stop();
  // Copied first: a session may unregister itself while being closed.
  std::vector<std::shared_ptr<Session>> open;
  for (auto& [id, weak] : sessions_)
    if (auto session = weak.lock()) open.push_back(std::move(session));
  for (auto& session : open) session->close();
}

void Server::join_workers() {
  streams_.stop();
  workers_.join();
}

void Server::reload(ReloadDone done) {
  asio::post(workers_, [this, done = std::move(done)] {
    try {
      auto next = build_clip_set(options_.clip_source.resolve());
      const std::size_t count = next->clips().size();
      clips_.replace(std::move(next));
      ++stats_.reloads;
      spdlog::info("reload: now serving {} clip(s)", count);
      done(std::nullopt, count);
    } catch (const std::exception& e) {
      ++stats_.reload_failures;
      const std::size_t kept = clips_.load()->clips().size();
      spdlog::error("reload failed, still serving the previous {} clip(s): {}", kept, e.what());
      done(std::string(e.what()), kept);
    }
  });
}

void Server::on_accept(StreamSocket socket, bool is_tcp) {
  if (stopping_) return;
  const std::uint64_t id = next_session_id_++;
  auto session = std::make_shared<Session>(*this, std::move(socket), id, is_tcp);
  ++stats_.connections_total;
  if (stats_.connections_active >= options_.config.max_connections) {
    ++stats_.connections_rejected;
    spdlog::warn("connection {} refused: max_connections {} reached", id,
                 options_.config.max_connections);
    session->reject(
        fmt::format("server is at max_connections ({})", options_.config.max_connections));
    return;
  }
  ++stats_.connections_active;
  sessions_[id] = session;
  session->start();
}

void Server::session_closed(std::uint64_t id) {
  // Called on the session's strand, which runs on the single I/O thread like this object.
  if (sessions_.erase(id) > 0) --stats_.connections_active;
}

}  // namespace mocap::daemon
