#include "stats_reply.hpp"

#include <algorithm>
#include <cstdint>
#include <string>

#include "clip_messages.hpp"
#include "rig_stats.hpp"
#include "server_name.hpp"

namespace mocap::daemon {
namespace {

// dds.N.* of every [[dds]] publication (docs/server.md "DDS output (ROS 2)").
void add_dds_stats(const ServerStats& stats, protocol::StatsReply& reply) {
  const std::size_t count = std::min<std::size_t>(stats.dds_publications, stats.dds.size());
  if (count == 0) return;
  reply.entries.push_back({"dds.publications", std::uint64_t{count}});
  for (std::size_t n = 0; n < count; ++n) {
    const ServerStats::DdsPublication& dds = stats.dds[n];
    const std::string key = "dds." + std::to_string(n) + ".";
    const auto add = [&](const char* name, std::uint64_t value) {
      reply.entries.push_back({key + name, value});
    };
    add("running", dds.running);
    add("domain_id", dds.domain_id);
    add("joint_states.samples_written", dds.joint_states_written);
    add("joint_states.matched_subscribers", dds.joint_states_matched);
    add("tf.samples_written", dds.tf_written);
    add("tf.matched_subscribers", dds.tf_matched);
    add("write_errors", dds.write_errors);
    add("slots_skipped", dds.slots_skipped);
    add("rate_mhz", dds.rate_mhz);
  }
}

}  // namespace

protocol::StatsReply build_stats_reply(const StatsSnapshot& snapshot) {
  const ServerStats& stats = snapshot.counters;
  protocol::StatsReply reply;
  const auto add = [&](std::string key, std::uint64_t value) {
    reply.entries.push_back({std::move(key), value});
  };
  reply.entries.push_back({"version", std::string(kServerName)});
  add("uptime_s",
      static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::seconds>(
                                     std::chrono::steady_clock::now() - snapshot.started_at)
                                     .count()));
  add("connections_total", stats.connections_total);
  add("connections_active", stats.connections_active);
  add("connections_rejected", stats.connections_rejected);
  add("requests", stats.requests);
  add("errors", stats.errors);
  add("frames_sent", stats.frames_sent);
  add("frames_dropped", stats.frames_dropped);
  add("frames_standby", stats.frames_standby);
  add("frames_caught_up", stats.frames_caught_up);
  add("subscriptions_active", stats.subscriptions_active);
  add("reloads", stats.reloads);
  add("reload_failures", stats.reload_failures);
  add("rss_bytes", resident_set_bytes());
  add("reply_bytes_held", snapshot.reply_bytes_held);
  add("session_subscriptions", snapshot.session_subscriptions);
  add("clip_count", snapshot.clips.clips().size());
  // The same entries build_clip_set checked against the payload limit when the clips loaded.
  for (const auto& clip : snapshot.clips.clips()) append_clip_stats(*clip, reply.entries);
  if (snapshot.rig != nullptr) append_rig_stats(snapshot.rig->status(), reply.entries);
  if (stats.tls_listeners != 0) {
    add("tls.listeners", stats.tls_listeners);
    add("tls.handshakes", stats.tls_handshakes);
    add("tls.handshake_failures", stats.tls_handshake_failures);
    add("tls.certificate_reloads", stats.tls_certificate_reloads);
    add("tls.certificate_reload_failures", stats.tls_certificate_reload_failures);
  }
  if (stats.auth_tokens != 0 || stats.auth_refused != 0) {
    add("auth.tokens", stats.auth_tokens);
    add("auth.refused", stats.auth_refused);
    add("auth.failures", stats.auth_failures);
    add("auth.delayed", stats.auth_delayed);
  }
  if (stats.osc_outputs != 0) {
    add("osc.outputs", stats.osc_outputs);
    add("osc.bundles_sent", stats.osc_bundles_sent);
    add("osc.messages_sent", stats.osc_messages_sent);
    add("osc.send_errors", stats.osc_send_errors);
    add("osc.slots_skipped", stats.osc_slots_skipped);
  }
  add_dds_stats(stats, reply);
  return reply;
}

}  // namespace mocap::daemon
