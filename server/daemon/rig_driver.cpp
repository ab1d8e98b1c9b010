#include "rig_driver.hpp"

#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/command_log.hpp"
#include "mocap/rig/cyclic_timer.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/safety_envelope.hpp"
#include "rig_backend.hpp"
#include "rig_playback.hpp"

namespace mocap::daemon {
namespace {

using protocol::ErrorCode;
using protocol::RigCommand;
using protocol::RigState;
using rig::EnvelopeState;
namespace command_log = rig::command_log;

constexpr std::size_t kJitterWindow = 16384;
constexpr double kArmFeedbackWait_s = 0.5;  // longest wait for device positions when arming

bool in_motion(EnvelopeState state) {
  return state == EnvelopeState::soft_start || state == EnvelopeState::tracking ||
         state == EnvelopeState::watchdog_stopping;
}

rig::RigConfig load_rig(const RigSettings& settings) {
  rig::RigConfig config;
  try {
    config = rig::load_rig_file(settings.file);
  } catch (const rig::RigFileError& e) {
    throw std::runtime_error(fmt::format("rig file: {}", e.what()));
  }
  if (!settings.interface.empty())
    for (auto& [name, transport] : config.transports)
      if (transport.kind == rig::TransportKind::socketcan) transport.interface = settings.interface;
  return config;
}

}  // namespace

struct RigDriver::Impl {
  // Work queued for the rig thread: a RIG_CONTROL command, a RIG_PLAYBACK selection (with the
  // playback built on the caller's thread), or the end of a session.
  struct Pending {
    enum class Kind { control, select, session_ended } kind = Kind::control;
    RigCommand command = RigCommand::stop;
    double seek_time = 0.0;
    std::uint64_t session = 0;
    Done done;
    std::unique_ptr<RigPlayback> playback;  // select: the playback to swap in
    RigPlaybackChoice choice;
  };

  RigSettings settings;
  rig::RigConfig config;
  const ClipStore* clips = nullptr;
  std::string backend_kind;
  std::unique_ptr<RigBackend> port;
  rig::ActuatorBackend* backend = nullptr;  // port->device()
  std::optional<rig::SafetyEnvelope> envelope;
  std::unique_ptr<RigPlayback> playback;
  double period_s = 0.0;
  // The tick clock; its counters and jitter window are guarded by status_mutex, so status()
  // reads them while the rig thread ticks.
  std::optional<rig::CyclicTimer> timer;

  std::thread thread;
  std::atomic<bool> stopping{false};
  std::atomic<bool> estop_requested{false};
  bool started = false;

  std::mutex pending_mutex;
  std::vector<Pending> pending;

  mutable std::mutex status_mutex;
  RigStatusSnapshot snapshot;  // ticks, missed_periods and jitter come from `timer`

  // Rig-thread state.
  bool playing = false;
  std::uint64_t controller = 0;  // session whose arm or start was accepted last; 0: none
  bool poses_withheld = false;   // on_client_lost = stop: no poses until the next arm
  bool faulted = false;          // a backend fault since the last arm
  bool connected = true;         // every device present (HID/USB devices can be unplugged)
  double rig_time = 0.0;         // sum of dt, for the command log
  std::vector<double> sources;
  std::vector<rig::ActuatorFeedback> feedback;
  std::unique_ptr<RigCommandLog> log;

  void record(const command_log::Line& line) {
    if (log) log->append(command_log::format(line));
  }
  void record_event(command_log::Kind kind) { record(command_log::event_line(kind, rig_time)); }

  RigState rig_state() const {
    const EnvelopeState state = envelope->state();
    if (state == EnvelopeState::estopped) return RigState::estopped;
    if (state == EnvelopeState::watchdog_disabled) return RigState::fault;
    if (state == EnvelopeState::disarmed) return RigState::disarmed;
    if (faulted) return RigState::fault;
    return playing ? RigState::running : RigState::armed;
  }

  RigCommandResult ok() const { return {rig_state(), std::nullopt, {}}; }
  RigCommandResult refuse(ErrorCode code, std::string text) const {
    return {rig_state(), code, std::move(text)};
  }

  void service_backend(double sim_dt, int wait_ms) { port->service(sim_dt, wait_ms); }

  void collect_faults() {
    for (rig::BackendFault& fault : backend->poll_faults()) {
      const bool fresh = snapshot.last_fault != fault.message;
      std::lock_guard lock(status_mutex);
      ++snapshot.backend_faults;
      if (fresh) spdlog::warn("rig: {}", fault.message);
      snapshot.last_fault = std::move(fault.message);
      if (in_motion(envelope->state())) faulted = true;
    }
  }

  // An unplugged device may come back anywhere: the rig disarms at once and stays disarmed
  // until a client arms it again, which soft-starts from the position the device reports.
  void check_connection() {
    const bool now = port->connected();
    if (now == connected) return;
    connected = now;
    if (now) {
      spdlog::info("rig: the device is back ({} reconnect(s)); arm again to resume",
                   port->reconnects());
      record_event(command_log::Kind::reconnected);
      return;
    }
    record_event(command_log::Kind::lost);
    playing = false;
    const bool was_armed = envelope->state() != EnvelopeState::disarmed &&
                           envelope->state() != EnvelopeState::estopped;
    if (was_armed) {
      envelope->disarm();
      record_event(command_log::Kind::envelope_disarm);
      backend->disarm();
    }
    std::lock_guard lock(status_mutex);
    ++snapshot.device_losses;
    snapshot.last_fault = fmt::format(
        "{}; rig {}: arm again once the device is back (soft start from its reported position)",
        snapshot.last_fault.empty() ? "a device was lost" : snapshot.last_fault,
        was_armed ? "disarmed" : "stays disarmed");
    spdlog::warn("rig: {}", snapshot.last_fault);
  }

  RigCommandResult arm() {
    if (envelope->state() == EnvelopeState::estopped)
      return refuse(ErrorCode::rig_unavailable,
                    "RIG_CONTROL arm: the rig is e-stopped; send disarm to acknowledge the e-stop, "
                    "then arm");
    if (in_motion(envelope->state())) return ok();
    if (!port->connected())
      return refuse(ErrorCode::rig_unavailable,
                    "RIG_CONTROL arm: a device of the rig is unplugged; arm once it is back "
                    "(rig.connected in STATS)");
    backend->arm();
    // Soft start begins where the devices report they are; wait briefly for their reports.
    const std::int64_t deadline =
        rig::monotonic_ns() + static_cast<std::int64_t>(kArmFeedbackWait_s * 1e9);
    for (;;) {
      feedback = backend->read_feedback();
      const auto positions = rig::reported_positions(feedback, config.actuators.size());
      bool ready = std::all_of(positions.begin(), positions.end(),
                               [](const auto& p) { return p.has_value(); });
      // Drives that report their enable state (CiA 402 walks its power states over cycles).
      for (const rig::ActuatorFeedback& item : feedback)
        if (item.actuator < config.actuators.size() &&
            config.actuators[item.actuator].protocol == rig::Protocol::cia402)
          ready &= item.enabled;
      if (ready || rig::monotonic_ns() >= deadline || estop_requested) break;
      service_backend(period_s, 2);
    }
    const auto positions = rig::reported_positions(feedback, config.actuators.size());
    envelope->clear_faults();
    if (!envelope->arm(positions)) {
      backend->disarm();
      std::string where;
      for (std::size_t i = 0; i < positions.size() && where.empty(); ++i) {
        const rig::ActuatorConfig& a = config.actuators[i];
        if (positions[i] && !(*positions[i] >= a.min_position && *positions[i] <= a.max_position))
          where = fmt::format("actuator '{}' reports {} outside [{}, {}]", a.name, *positions[i],
                              a.min_position, a.max_position);
      }
      return refuse(ErrorCode::rig_unavailable,
                    "RIG_CONTROL arm: the safety envelope refused to arm: " +
                        (where.empty() ? std::string("a device is outside its limits") : where));
    }
    record(command_log::arm_line(rig_time, positions));
    faulted = false;
    poses_withheld = false;
    spdlog::info("rig: armed");
    return ok();
  }

  RigCommandResult select(Pending& item) {
    if (playing)
      return refuse(ErrorCode::rig_unavailable,
                    "RIG_PLAYBACK: the rig is playing; send RIG_CONTROL stop first");
    playback = std::move(item.playback);
    record(command_log::clip_line(playback->clip_name(), item.choice.mode));
    {
      std::lock_guard lock(status_mutex);
      snapshot.clip = playback->clip_name();
      snapshot.mode = item.choice.mode;
      snapshot.speed = item.choice.speed;
      snapshot.loop = item.choice.loop;
    }
    spdlog::info("rig: playing clip \"{}\" ({}, speed {}, {}; selected by session {})",
                 playback->clip_name(), item.choice.mode, item.choice.speed,
                 item.choice.loop ? "loop" : "once", item.session);
    return ok();
  }

  RigCommandResult execute(RigCommand command, double seek_time, std::uint64_t session) {
    switch (command) {
      case RigCommand::arm:
      case RigCommand::start: {
        if (poses_withheld && in_motion(envelope->state()))
          return refuse(ErrorCode::rig_unavailable,
                        fmt::format("RIG_CONTROL {}: the rig is stopping because its controlling "
                                    "client left (on_client_lost = stop); arm once it has stopped",
                                    protocol::rig_command_name(command)));
        RigCommandResult result = command == RigCommand::arm ? arm() : start();
        // The session whose arm or start was accepted last controls the rig (the deadman).
        if (!result.error) controller = session;
        return result;
      }
      case RigCommand::disarm:
        playing = false;
        controller = 0;
        if (envelope->state() == EnvelopeState::estopped) {
          envelope->reset_estop();
          record_event(command_log::Kind::envelope_reset);
          spdlog::info("rig: e-stop acknowledged");
        } else {
          envelope->disarm();
          record_event(command_log::Kind::envelope_disarm);
        }
        return ok();
      case RigCommand::estop:
        playing = false;
        controller = 0;
        envelope->estop();
        record_event(command_log::Kind::envelope_estop);
        spdlog::warn("rig: e-stop (RIG_CONTROL)");
        return ok();
      case RigCommand::stop:
        playing = false;
        return ok();
      case RigCommand::seek:
        if (!playback->seek(seek_time))
          return refuse(ErrorCode::invalid_argument,
                        fmt::format("RIG_CONTROL.seek_time: {} is not a time in clip \"{}\" "
                                    "(0..{:.3f} s{})",
                                    seek_time, playback->clip_name(), playback->duration(),
                                    playback->wraps() ? ", or later: the playback loops" : ""));
        return ok();
      case RigCommand::select:
        return refuse(ErrorCode::invalid_argument,
                      "RIG_CONTROL.command: select is the answer to RIG_PLAYBACK, not a command");
    }
    return refuse(ErrorCode::invalid_argument, "RIG_CONTROL.command: unknown command");
  }

  RigCommandResult start() {
    if (!in_motion(envelope->state()))
      return refuse(ErrorCode::rig_unavailable,
                    "RIG_CONTROL start: the rig is not armed (send arm first)");
    playback->rewind_if_finished();
    playing = true;
    return ok();
  }

  // The client deadman: the controlling session ended while the rig moves.
  void session_ended(std::uint64_t session) {
    if (session == 0 || session != controller) return;
    controller = 0;
    if (!in_motion(envelope->state())) return;
    const std::string& policy = settings.on_client_lost;
    std::string what;
    if (policy == "stop") {
      playing = false;
      poses_withheld = true;
      what = fmt::format(
          "poses stopped: the watchdog brings the rig to rest ({}) within {:.3g} s and disables "
          "it; arm again to go on",
          rig::to_string(config.watchdog_action), config.watchdog_timeout_s());
    } else if (policy == "hold") {
      playing = false;
      what = "playback paused: the rig holds its pose, armed, until a client sends start";
    } else {
      what = "the rig goes on (on_client_lost = continue)";
    }
    record(command_log::client_lost_line(rig_time, session, policy));
    const std::string text =
        fmt::format("session {}, which controlled the rig, ended: {}", session, what);
    spdlog::warn("rig: {}", text);
    std::lock_guard lock(status_mutex);
    ++snapshot.clients_lost;
    snapshot.last_client_lost = text;
  }

  RigCommandResult apply_pending(Pending& item) {
    switch (item.kind) {
      case Pending::Kind::select:
        return select(item);
      case Pending::Kind::session_ended:
        session_ended(item.session);
        return ok();
      case Pending::Kind::control:
        break;
    }
    return execute(item.command, item.seek_time, item.session);
  }

  void run_pending() {
    std::vector<Pending> batch;
    {
      std::lock_guard lock(pending_mutex);
      batch.swap(pending);
    }
    for (Pending& item : batch) {
      RigCommandResult result;
      try {
        result = apply_pending(item);
      } catch (const std::exception& e) {
        result = refuse(ErrorCode::rig_unavailable, fmt::format("RIG_CONTROL: {}", e.what()));
      }
      publish();
      if (item.done) item.done(std::move(result));
    }
  }

  void tick(double dt) {
    run_pending();
    if (estop_requested.exchange(false) && envelope->state() != EnvelopeState::estopped) {
      playing = false;
      envelope->estop();
      record_event(command_log::Kind::envelope_estop);
    }
    const EnvelopeState before = envelope->state();
    // Poses feed the envelope while armed; a finished (non-looping) playback, or the deadman's
    // stop, ends them and the watchdog brings the rig to rest and disables it.
    if (in_motion(before) && !playback->finished() && !poses_withheld) {
      playback->evaluate(sources);
      envelope->submit_pose(sources);
      if (log) record(command_log::pose_line(rig_time, playback->time(), playback->used_values()));
    }
    const rig::EnvelopeOutput out = envelope->tick(dt);
    if (log) record(command_log::tick_line(rig_time, out, dt));
    rig::apply(out, *backend);
    if (envelope->state() != before) record(command_log::state_line(rig_time, envelope->state()));
    // Time runs only while tracking, so soft start reaches the pose the playback starts at.
    if (playing && envelope->state() == EnvelopeState::tracking) {
      playback->advance(dt);
      if (playback->finished()) {
        playing = false;
        record_event(command_log::Kind::poses_stopped);
        spdlog::info("rig: playback reached the end of clip \"{}\"", playback->clip_name());
      }
    }
    if (!in_motion(envelope->state())) {
      playing = false;
      controller = 0;  // nothing moves: nobody needs to be watched
    }
    auto latest = backend->read_feedback();
    for (rig::ActuatorFeedback& item : latest)
      if (item.actuator < feedback.size()) feedback[item.actuator] = item;
    collect_faults();
    service_backend(dt, 0);
    check_connection();
    rig_time += dt;
  }

  void publish() {
    std::lock_guard lock(status_mutex);
    RigStatusSnapshot& s = snapshot;
    s.state = rig_state();
    s.envelope_state = rig::to_string(envelope->state());
    s.faults = envelope->latched_faults();
    s.playing = playing;
    s.playback_time = playback->time();
    s.connected = connected;
    s.reconnects = port ? port->reconnects() : 0;
    s.controller = controller;
    if (log) s.command_log = log->status();
    for (std::size_t i = 0; i < s.actuators.size(); ++i) {
      RigActuatorStatus& a = s.actuators[i];
      a.commanded = envelope->commanded(i).position;
      a.target = envelope->target(i);
      a.actual = i < feedback.size() ? feedback[i].position : std::nullopt;
      a.error = a.actual ? std::optional<double>(a.commanded - *a.actual) : std::nullopt;
    }
  }

  void run() {
    pthread_setname_np(pthread_self(), "mocapd-rig");
    if (settings.realtime_priority > 0) {
      // A late tick is a late setpoint (or a watchdog trip): real-time scheduling, and locked,
      // pre-faulted memory so no tick waits for a page fault.
      const std::string refused = rig::prepare_realtime_thread(settings.realtime_priority);
      if (!refused.empty()) spdlog::warn("rig: {}", refused);
    }
    timer->start();
    double dt = period_s;
    while (!stopping) {
      try {
        tick(dt);
      } catch (const std::exception& e) {
        // A backend that throws (e.g. a vanished interface) must not leave motion running.
        spdlog::error("rig: {}; e-stopping", e.what());
        {
          std::lock_guard lock(status_mutex);
          ++snapshot.backend_faults;
          snapshot.last_fault = e.what();
        }
        envelope->estop();
        playing = false;
        try {
          backend->estop();
        } catch (const std::exception&) {
        }
      }
      if (log) log->flush_if_due(rig::monotonic_ns());
      publish();
      // After missed periods the timer resynchronises (no burst of catch-up ticks) and the
      // next tick integrates the time that really passed.
      dt = period_s * static_cast<double>(timer->wait() + 1);
    }
    // Leave the drives switched off.
    try {
      if (envelope->state() != EnvelopeState::estopped) {
        envelope->disarm();
        rig::apply(envelope->tick(period_s), *backend);
      }
      backend->close();
    } catch (const std::exception& e) {
      spdlog::error("rig: closing the backend: {}", e.what());
    }
    std::vector<Pending> left;
    {
      std::lock_guard lock(pending_mutex);
      left.swap(pending);
    }
    for (Pending& item : left)
      if (item.done)
        item.done(refuse(ErrorCode::rig_unavailable, "RIG_CONTROL: the rig is shutting down"));
  }
};

RigDriver::RigDriver(const RigSettings& settings, const ClipStore& clips)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.settings = settings;
  d.clips = &clips;
  d.config = load_rig(settings);
  d.backend_kind = choose_rig_backend(settings, d.config);
  const auto set = clips.load();
  std::shared_ptr<const motion::Clip> clip =
      settings.clip.empty() ? (set->clips().empty() ? nullptr : set->clips().front())
                            : set->find(settings.clip);
  if (!clip) throw std::runtime_error(fmt::format("rig.clip: no clip named \"{}\"", settings.clip));
  try {
    d.playback = std::make_unique<RigPlayback>(settings, clip, d.config);
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("rig file {}: {}", settings.file.string(), e.what()));
  }
  d.envelope.emplace(d.config);
  d.period_s = 1.0 / d.config.update_rate_hz;
  d.timer.emplace(static_cast<std::int64_t>(std::llround(d.period_s * 1e9)), kJitterWindow,
                  &d.status_mutex);
  d.sources.resize(d.config.actuators.size());
  d.feedback.resize(d.config.actuators.size());
  for (std::size_t i = 0; i < d.feedback.size(); ++i) d.feedback[i].actuator = i;
  RigStatusSnapshot& s = d.snapshot;
  s.rig_name = d.config.name;
  s.backend = d.backend_kind;
  s.rate_hz = d.config.update_rate_hz;
  s.clip = clip->name;
  s.mode = settings.mode;
  s.speed = settings.speed;
  s.loop = settings.loop;
  s.on_client_lost = settings.on_client_lost;
  for (const rig::ActuatorConfig& actuator : d.config.actuators)
    s.actuators.push_back({actuator.name, actuator.home_position, actuator.home_position, {}, {}});
}

RigDriver::~RigDriver() { stop(); }

void RigDriver::start() {
  Impl& d = *impl_;
  if (d.started) return;
  d.port = std::make_unique<RigBackend>(d.backend_kind, d.config);
  d.backend = &d.port->device();
  d.backend->open();
  if (!d.settings.command_log.empty()) {
    // Written at once: a log that cannot take its header stops the start, with the reason.
    const std::string header =
        command_log::format(command_log::rig_line(d.config.name, d.config.actuators.size(),
                                                  d.config.update_rate_hz)) +
        command_log::format(command_log::clip_line(d.playback->clip_name(), d.settings.mode)) +
        command_log::format(command_log::channels_line(d.playback->used_channels()));
    d.log = std::make_unique<RigCommandLog>(
        d.settings.command_log, std::chrono::milliseconds(d.settings.command_log_flush_ms), header);
  }
  d.publish();
  d.started = true;
  if (d.settings.armed_on_start) {
    // Session 0: started by the configuration, so no client's departure stops it.
    command(RigCommand::arm, 0.0, 0, [](RigCommandResult result) {
      if (result.error) spdlog::error("rig: armed_on_start: {}", result.text);
    });
    if (d.settings.play_on_start)
      command(RigCommand::start, 0.0, 0, [](RigCommandResult result) {
        if (result.error) spdlog::error("rig: play_on_start: {}", result.text);
      });
  }
  d.thread = std::thread([&d] { d.run(); });
  spdlog::info("rig \"{}\": {} actuator(s) at {} Hz on the {} backend, playing clip \"{}\" ({})",
               d.config.name, d.config.actuators.size(), d.config.update_rate_hz, d.backend_kind,
               d.playback->clip_name(), d.settings.mode);
}

void RigDriver::stop() {
  Impl& d = *impl_;
  if (!d.started) return;
  d.stopping = true;
  if (d.thread.joinable()) d.thread.join();
  if (d.log) {
    d.log->close();
    const RigCommandLogStatus status = d.log->status();
    if (status.state == "ok")
      spdlog::info("rig: command log {} closed ({} bytes)", d.settings.command_log.string(),
                   status.bytes);
    std::lock_guard lock(d.status_mutex);
    d.snapshot.command_log = status;
  }
  d.started = false;
}

void RigDriver::estop() noexcept { impl_->estop_requested = true; }

void RigDriver::command(RigCommand command, double seek_time, std::uint64_t session, Done done) {
  Impl& d = *impl_;
  if (command == RigCommand::estop) d.estop_requested = true;  // even if the queue is slow
  if (!d.started || d.stopping) {
    done({protocol::RigState::disarmed, ErrorCode::rig_unavailable,
          "RIG_CONTROL: the rig is not running"});
    return;
  }
  Impl::Pending item;
  item.kind = Impl::Pending::Kind::control;
  item.command = command;
  item.seek_time = seek_time;
  item.session = session;
  item.done = std::move(done);
  std::lock_guard lock(d.pending_mutex);
  d.pending.push_back(std::move(item));
}

void RigDriver::session_ended(std::uint64_t session) {
  Impl& d = *impl_;
  if (!d.started || d.stopping || session == 0) return;
  Impl::Pending item;
  item.kind = Impl::Pending::Kind::session_ended;
  item.session = session;
  std::lock_guard lock(d.pending_mutex);
  d.pending.push_back(std::move(item));
}

void RigDriver::select(const RigPlaybackChoice& choice, std::uint64_t session, Done done) {
  Impl& d = *impl_;
  const auto fail = [&](ErrorCode code, std::string text) {
    done({status().state, code, std::move(text)});
  };
  if (!d.started || d.stopping)
    return fail(ErrorCode::rig_unavailable, "RIG_PLAYBACK: the rig is not running");
  const std::shared_ptr<const motion::Clip> clip = d.clips->load()->find(choice.clip);
  if (!clip)
    return fail(ErrorCode::unknown_clip,
                fmt::format("RIG_PLAYBACK.clip: no clip named \"{}\"", choice.clip));
  if (choice.mode != "raw" && choice.mode != "fit" && choice.mode != "loop")
    return fail(ErrorCode::invalid_argument,
                fmt::format("RIG_PLAYBACK.mode: \"{}\" is not raw, fit or loop", choice.mode));
  if (choice.mode == "loop" && !clip->loop)
    return fail(ErrorCode::unsupported,
                fmt::format("RIG_PLAYBACK.mode: clip \"{}\" has no loop: {}", clip->name,
                            clip->loop_unavailable));
  if (!(choice.speed > 0.0 && choice.speed <= 100.0))
    return fail(ErrorCode::invalid_argument,
                fmt::format("RIG_PLAYBACK.speed: must be in (0, 100], got {}", choice.speed));
  RigSettings settings = d.settings;
  settings.clip = clip->name;
  settings.mode = choice.mode;
  settings.speed = choice.speed;
  settings.loop = choice.loop;
  settings.start_time = 0.0;
  std::unique_ptr<RigPlayback> playback;
  try {
    playback = std::make_unique<RigPlayback>(settings, clip, d.config);
  } catch (const std::exception& e) {
    return fail(ErrorCode::invalid_argument,
                fmt::format("RIG_PLAYBACK.clip: clip \"{}\" cannot drive rig \"{}\": {}",
                            clip->name, d.config.name, e.what()));
  }
  Impl::Pending item;
  item.kind = Impl::Pending::Kind::select;
  item.command = RigCommand::select;
  item.session = session;
  item.done = std::move(done);
  item.playback = std::move(playback);
  item.choice = choice;
  std::lock_guard lock(d.pending_mutex);
  d.pending.push_back(std::move(item));
}

RigStatusSnapshot RigDriver::status() const {
  const Impl& d = *impl_;
  RigStatusSnapshot copy;
  std::vector<double> jitter;
  {
    // The rig thread takes this lock every tick: copy under it, sort outside it.
    std::lock_guard lock(d.status_mutex);
    copy = d.snapshot;
    const rig::CycleStatistics timing = d.timer->counters();
    copy.ticks = timing.ticks;
    copy.missed_periods = timing.missed_periods;
    copy.jitter_max_us = timing.jitter_max_us;
    d.timer->copy_jitter_window(jitter);
  }
  copy.jitter_p50_us = rig::percentile(jitter, 0.5);
  copy.jitter_p99_us = rig::percentile(std::move(jitter), 0.99);
  return copy;
}

}  // namespace mocap::daemon
