#include "server.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <asio/post.hpp>

#include "session.hpp"
#include "tls_context.hpp"
#if MOCAP_HAVE_OSC
#include "dds_publisher.hpp"
#include "osc_publisher.hpp"
#endif

namespace mocap::daemon {

std::vector<ClipSpec> ClipListSource::resolve() const {
  std::vector<ClipSpec> specs;
  if (config_file) specs = load_config_file(*config_file).clips;
  merge_clips(specs, flag_clips);
  // Only a start without clips serves the demo: a reload that finds none (an emptied or
  // half-written config) must not replace every served clip with it.
  if (specs.empty())
    throw ConfigError(fmt::format(
        "{}: declares no [[clip]] and no --clip flag was given; a reload needs at least one clip",
        config_file ? config_file->string() : std::string("the command line")));
  return specs;
}

Server::Server(asio::io_context& io, ServerOptions options)
    : io_(io),
      options_(std::move(options)),
      clips_(build_clip_set(options_.config.clips, options_.config.load_threads)),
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
      notifier_(io, options_.notify_service_manager),
      rig_(options_.config.rig ? std::make_unique<RigDriver>(*options_.config.rig, clips_)
                               : nullptr),
      access_(options_.config, stats_),
      started_at_(std::chrono::steady_clock::now()),
      session_context_{.config = options_.config,
                       .clips = clips_,
                       .stats = stats_,
                       .streams = streams_,
                       .workers = workers_,
                       .rig = rig_.get(),
                       .started_at = started_at_,
                       .reply_bytes = reply_bytes_,
                       .host = *this,
                       .access = access_} {
  if (options_.config.rig) {
    const std::string& name = options_.config.rig->estop_signal;
    estop_signal_ = name == "SIGUSR1" ? SIGUSR1 : name == "SIGUSR2" ? SIGUSR2 : 0;
    if (estop_signal_ != 0) signals_.add(estop_signal_);
  }
#if MOCAP_HAVE_OSC
  // Checked against the clips just loaded (the config parser rejects [[osc]] without OSC).
  if (!options_.config.osc.empty())
    osc_ = std::make_shared<OscPublishers>(options_.config.osc, clips_, stats_);
#endif
#if MOCAP_HAVE_DDS
  // The same for [[dds]]; the DDS entities themselves are made by start().
  if (!options_.config.dds.empty())
    dds_ = std::make_shared<DdsPublishers>(options_.config.dds, clips_, stats_);
#endif
}

Server::~Server() { join_workers(); }

std::vector<std::string> Server::start() {
  const ServerConfig& config = options_.config;
  std::vector<EndpointSpec> specs;
  for (const std::string& text : config.listen) specs.push_back(parse_endpoint(text));
  for (const EndpointSpec& spec : specs)
    if (spec.tls && !config.tls)
      throw ConfigError(fmt::format(
          "listen {}: a tls:// listener needs a [server.tls] table with certificate and "
          "private_key",
          spec.to_string()));
  if (config.tls) tls_context_ = make_tls_context(*config.tls);
  std::vector<std::string> endpoints;
  for (const EndpointSpec& spec : specs) {
    auto listener = std::make_unique<Listener>(
        io_, spec, [this, tls = spec.tls](StreamSocket socket, bool is_tcp) {
          on_accept(std::move(socket), is_tcp, tls);
        });
    check_exposure(*listener, spec);
    if (spec.tls) ++stats_.tls_listeners;
    endpoints.push_back(listener->bound());
    listeners_.push_back(std::move(listener));
  }
  if (rig_) rig_->start();
  streams_.start();
#if MOCAP_HAVE_OSC
  if (osc_) osc_->start();
#endif
#if MOCAP_HAVE_DDS
  if (dds_) dds_->start();
#endif
  if (options_.port_file) write_port_file(endpoints);
  for (auto& listener : listeners_) listener->start();
  wait_for_signal();

  spdlog::info("{} listening on {}", kServerName, fmt::join(endpoints, ", "));
  for (const auto& clip : clips_.load()->clips())
    spdlog::info("clip \"{}\": {} bones, {} frames at {} fps ({:.3f} s)", clip->name,
                 clip->skeleton.bone_count(), clip->raw.frame_count(), clip->raw.fps(),
                 clip->raw.duration());
  // Clips loaded (constructor), every listener accepting: now clients can be served.
  notifier_.ready([this] {
    return ServiceStatus{clips_.load()->clips().size(), stats_.connections_active.load(),
                         stats_.subscriptions_active.load()};
  });
  return endpoints;
}

void Server::write_port_file(const std::vector<std::string>& endpoints) const {
  // Written aside, synced and renamed, so a reader polling for the file never sees half of it;
  // every step is checked and the result read back, so a full disk (or a file size limit)
  // stops the start with the reason instead of leaving an empty file behind.
  const std::filesystem::path path = *options_.port_file;
  const std::filesystem::path temporary = path.string() + ".tmp";
  std::string text;
  for (const std::string& endpoint : endpoints) text += endpoint + '\n';
  const auto fail = [&](const std::string& what, int error) {
    ::unlink(temporary.c_str());
    throw std::runtime_error(
        fmt::format("--port-file {}: {}: {}", path.string(), what, std::strerror(error)));
  };
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(fmt::format("cannot create {}", temporary.string()), errno);
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : ENOSPC;
      ::close(fd);
      fail(fmt::format("cannot write {}", temporary.string()), error);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 && errno != EINVAL) {
    const int error = errno;
    ::close(fd);
    fail(fmt::format("cannot sync {}", temporary.string()), error);
  }
  if (::close(fd) != 0) fail(fmt::format("cannot close {}", temporary.string()), errno);
  if (::rename(temporary.c_str(), path.c_str()) != 0)
    fail(fmt::format("cannot rename {} to it", temporary.string()), errno);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open it to read it back", errno);
  const std::string read_back{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (read_back != text) {
    ::unlink(path.c_str());  // no reader may take a wrong file for the endpoints
    throw std::runtime_error(
        fmt::format("--port-file {}: reads back {} bytes that differ from the {} written",
                    path.string(), read_back.size(), text.size()));
  }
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
      reload_tls_certificate();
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
  clips_.cancel_loads();  // a reload building a library gives up instead of holding up the exit
  notifier_.stopping();
  for (auto& listener : listeners_) listener->stop();
  asio::error_code ignored;
  signals_.cancel(ignored);
  if (rig_) rig_->stop();
  stop_outputs();
  // Copied first: a session may unregister itself while being closed.
  std::vector<std::shared_ptr<Session>> open;
  for (auto& [id, slot] : sessions_)
    if (auto session = slot.session.lock()) open.push_back(std::move(session));
  for (auto& session : open) session->close();
}

void Server::stop_outputs() {
#if MOCAP_HAVE_OSC
  if (osc_) osc_->stop();
#endif
#if MOCAP_HAVE_DDS
  if (dds_) dds_->stop();
#endif
}

void Server::join_workers() {
  stop_outputs();
  streams_.stop();
  workers_.join();
}

void Server::reload(ReloadDone done) {
  // The service manager sees every reload, SIGHUP or RELOAD, and when it ends either way.
  notifier_.reloading();
  done = [this, finish = std::move(done)](std::optional<std::string> error, std::size_t clips) {
    notifier_.reloaded(error);
    finish(std::move(error), clips);
  };
  asio::post(workers_, [this, done = std::move(done)] {
    try {
      auto next = build_clip_set(options_.clip_source.resolve(), options_.config.load_threads,
                                 &clips_.loads_cancelled());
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
    } catch (...) {
      // Nothing may escape into the pool's thread: it would end the process.
      ++stats_.reload_failures;
      spdlog::error("reload failed with an exception that is not a std::exception");
      done(std::string("unexpected failure"), clips_.load()->clips().size());
    }
  });
}

void Server::check_exposure(const Listener& listener, const EndpointSpec& spec) const {
  const ServerConfig& config = options_.config;
  if (!listener.reachable_off_machine() || spec.tls || access_.has_tokens()) return;
  if (!config.allow_insecure_remote)
    throw ConfigError(fmt::format(
        "listen {}: other machines can reach this listener, and it has neither TLS nor an auth "
        "token: listen on tls://{} with [server.tls], set server.auth_token, or set "
        "server.allow_insecure_remote = true to serve it in clear anyway",
        listener.bound(), spec.to_string()));
  spdlog::warn(
      "listen {}: reachable from other machines in clear text, without TLS or an auth token "
      "(server.allow_insecure_remote = true): anyone on the network can control this server",
      listener.bound());
}

void Server::reload_tls_certificate() {
  if (!options_.config.tls) return;
  const TlsSettings& tls = *options_.config.tls;
  try {
    tls_context_ = make_tls_context(tls);
    ++stats_.tls_certificate_reloads;
    spdlog::info("SIGHUP: TLS certificate {} and key {} reloaded for new connections",
                 tls.certificate.string(), tls.private_key.string());
  } catch (const std::exception& e) {
    ++stats_.tls_certificate_reload_failures;
    spdlog::error(
        "SIGHUP: TLS certificate reload failed, new connections keep the previous one: {}",
        e.what());
  }
}

void Server::on_accept(StreamSocket socket, bool is_tcp, bool tls) {
  if (stopping_) return;
  const std::uint64_t id = next_session_id_++;
  std::string peer = peer_of(socket);
  auto session = std::make_shared<Session>(session_context_, std::move(socket), id, is_tcp, peer,
                                           tls ? tls_context_ : nullptr);
  ++stats_.connections_total;
  if (std::string reason = refusal_reason(peer); !reason.empty()) {
    ++stats_.connections_rejected;
    spdlog::warn("connection {} from {} refused: {}", id, peer, reason);
    session->reject(std::move(reason));
    return;
  }
  ++stats_.connections_active;
  ++connections_per_peer_[peer];
  sessions_[id] = SessionSlot{session, std::move(peer)};
  session->start();
}

std::string Server::refusal_reason(const std::string& peer) const {
  const ServerConfig& config = options_.config;
  if (stats_.connections_active >= config.max_connections)
    return fmt::format("server is at max_connections ({})", config.max_connections);
  const std::uint32_t per_peer = connections_per_peer_limit(config);
  const auto held = connections_per_peer_.find(peer);
  if (held != connections_per_peer_.end() && held->second >= per_peer)
    return fmt::format("peer {} holds max_connections_per_peer ({}) connections already", peer,
                       per_peer);
  return {};
}

void Server::session_closed(std::uint64_t id) {
  // Called on the session's strand, which runs on the single I/O thread like this object.
  if (const auto slot = sessions_.find(id); slot != sessions_.end()) {
    if (const auto peer = connections_per_peer_.find(slot->second.peer);
        peer != connections_per_peer_.end() && --peer->second == 0)
      connections_per_peer_.erase(peer);
    sessions_.erase(slot);
    --stats_.connections_active;
  }
  if (rig_) rig_->session_ended(id);  // the client deadman (docs/rig-safety.md)
}

}  // namespace mocap::daemon
