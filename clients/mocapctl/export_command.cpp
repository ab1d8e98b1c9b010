// `mocapctl export CLIP --format bvh|amc|csv [--mode raw|fit|loop] [--cycles N | --seconds S]
//                 [--rate HZ] --out FILE [--out-asf FILE]`: the file `mocap export` writes, of
// what a running mocapd plays (docs/export.md "mocapctl export"). The frame times, the output
// files and everything after sampling are mocap::motion's clip_export.hpp, which `mocap export`
// uses too; the dof values at those times come from the server (pipelined QUERY batches).

#include <algorithm>
#include <deque>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "arguments.hpp"
#include "asf_from_wire.hpp"
#include "command.hpp"
#include "mocap/motion/clip_export.hpp"

namespace mocap::ctl {

namespace {

// Each POSES answer stays well under the 16 MiB frame limit; four in flight stay under the
// 32 MiB of replies mocapd holds for one session (docs/server.md "Memory and connection bounds").
constexpr std::size_t kBatchPayloadBytes = 4u << 20;
constexpr std::size_t kMaxBatchTimes = 4096;
constexpr std::size_t kBatchesInFlight = 4;

struct ExportOptions {
  std::string clip;
  std::string format;  // empty: from --out's extension
  std::string mode = "raw";
  std::optional<int> cycles;
  std::optional<double> seconds;
  std::optional<double> rate;
  std::string out_path;
  std::string out_asf_path;
};

motion::SampleMode sample_mode(protocol::QueryMode mode) {
  switch (mode) {
    case protocol::QueryMode::fit:
      return motion::SampleMode::fit;
    case protocol::QueryMode::loop:
      return motion::SampleMode::loop;
    default:
      return motion::SampleMode::raw;
  }
}

protocol::ClipInfo find_clip(client::Client& client, const std::string& name) {
  const std::vector<protocol::ClipInfo> clips = client.list_clips();
  for (const protocol::ClipInfo& clip : clips)
    if (clip.name == name) return clip;
  std::string served;
  for (const protocol::ClipInfo& clip : clips) served += (served.empty() ? "" : ", ") + clip.name;
  throw UsageError("the server has no clip \"" + name +
                   "\" (it serves: " + (served.empty() ? "none" : served) + ")");
}

// Times in batches whose POSES answers stay under kBatchPayloadBytes: dof values of every bone
// (values_per_pose) plus each time's clip_time.
std::size_t batch_size(std::size_t values_per_pose, std::size_t bones) {
  const std::size_t per_time = 8 * (1 + values_per_pose);
  const std::size_t layout = 8 + 3 * bones;
  const std::size_t fits =
      kBatchPayloadBytes > layout ? (kBatchPayloadBytes - layout) / per_time : 0;
  return std::clamp<std::size_t>(fits, 1, kMaxBatchTimes);
}

// Copies one POSES answer (the times from `first`) into `values`, after checking it holds every
// bone's dof values in ASF order, which is the AMC channel layout.
void take_batch(client::Client& client, std::uint32_t id, std::size_t first, std::size_t count,
                std::size_t channels, std::vector<double>& values) {
  protocol::Message reply = client.wait(id);
  const auto* poses = std::get_if<protocol::Poses>(&reply.body);
  if (poses == nullptr)
    throw client::ProtocolError(
        "server answered QUERY " + std::to_string(id) + " with " +
        std::string(protocol::message_type_name(protocol::message_type(reply.body))));
  bool in_order = poses->layout.kind == protocol::PoseKind::dof_values &&
                  !poses->layout.velocities && poses->layout.values_per_pose() == channels;
  for (std::size_t i = 0; in_order && i < poses->layout.bones.size(); ++i)
    in_order = poses->layout.bones[i] == i;
  if (!in_order || poses->clip_times.size() != count || poses->values.size() != count * channels)
    throw client::ProtocolError("server answered QUERY " + std::to_string(id) + " (" +
                                std::to_string(count) +
                                " times, dof_values of every bone) with another layout or count");
  std::copy(poses->values.begin(), poses->values.end(),
            values.begin() + static_cast<std::ptrdiff_t>(first * channels));
}

// The dof values of every bone at the plan's times, frame-major, asked for in pipelined batches
// with at most kBatchesInFlight unanswered (so neither side blocks writing to the other).
std::vector<double> query_dof_values(client::Client& client, const std::string& clip,
                                     protocol::QueryMode mode, const motion::ExportPlan& plan,
                                     std::size_t channels, std::size_t bones) {
  if (!client.has_capability("query"))
    throw client::CapabilityError("server does not offer the 'query' capability");
  std::vector<double> values(plan.frames * channels);
  const std::size_t batch = batch_size(channels, bones);
  struct Pending {
    std::uint32_t id;
    std::size_t first;
    std::size_t count;
  };
  std::deque<Pending> pending;
  std::size_t next = 0;
  while (next < plan.frames || !pending.empty()) {
    while (next < plan.frames && pending.size() < kBatchesInFlight) {
      protocol::Query query{.clip = clip,
                            .mode = mode,
                            .kind = protocol::PoseKind::dof_values,
                            .velocities = false,
                            .bones = {},
                            .times = {}};
      const std::size_t count = std::min(batch, plan.frames - next);
      for (std::size_t f = next; f < next + count; ++f) query.times.push_back(plan.frame_time(f));
      pending.push_back({client.send(std::move(query)), next, count});
      next += count;
    }
    const Pending done = pending.front();
    pending.pop_front();
    take_batch(client, done.id, done.first, done.count, channels, values);
  }
  return values;
}

int run_export(const GlobalOptions& global, const ExportOptions& options) {
  const protocol::QueryMode mode = parse_mode(options.mode);
  const motion::ExportTiming timing{.mode = sample_mode(mode),
                                    .cycles = options.cycles,
                                    .seconds = options.seconds,
                                    .rate = options.rate};
  // Everything that needs no server is checked before connecting.
  const motion::ExportOutputs outputs = subcommand::invalid_argument_as_usage("", [&] {
    return motion::resolve_export_outputs(options.format, options.out_path, options.out_asf_path);
  });
  subcommand::invalid_argument_as_usage("", [&] { motion::check_export_timing(timing); });

  client::Client client = connect(global, "mocapctl export");
  const protocol::ClipInfo info = find_clip(client, options.clip);
  if (mode == protocol::QueryMode::loop && !info.loop.has_loop)
    throw UsageError("clip \"" + options.clip +
                     "\" has no loop on the server (LIST_CLIPS: has_loop false), so there is "
                     "nothing to export in --mode loop");
  const protocol::Skeleton skeleton = client.get_skeleton(options.clip);
  motion::AsfSkeleton asf = asf_from_wire(skeleton);
  std::size_t channels = 0;
  for (const motion::AsfBone& bone : asf.bones) channels += bone.dofs.size();

  const motion::ExportClip offered{.duration = info.duration_s,
                                   .fps = info.fps,
                                   .loop_period = info.loop.period_s,
                                   .bone_count = asf.bones.size()};
  const motion::ExportPlan plan = subcommand::invalid_argument_as_usage(
      "", [&] { return motion::plan_export(timing, offered); });
  std::vector<double> values =
      query_dof_values(client, options.clip, mode, plan, channels, asf.bones.size());

  const std::string source = "clip \"" + options.clip + "\"";
  const motion::AngleUnit angle = asf.units.angle;  // SPEC 4.2: dof_values in its angle_unit
  const motion::ExportedFrames frames = subcommand::invalid_argument_as_usage(source, [&] {
    return motion::make_exported_frames(std::move(asf), angle, std::move(values), plan,
                                        "mocapctl export", source + " on " + global.server);
  });
  subcommand::invalid_argument_as_usage(
      source, [&] { motion::write_export(frames, outputs, subcommand::write_file); });
  std::cout << motion::export_summary(outputs, plan) << '\n';
  return kExitOk;
}

}  // namespace

Command add_export_command(CLI::App& parent, const GlobalOptions& global) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* app = parent.add_subcommand(
      "export",
      "Write what the server plays (raw, fitted, N loop cycles) as the BVH, ASF/AMC or CSV file "
      "`mocap export` writes (QUERY dof_values)");
  add_clip_argument(*app, options->clip);
  app->add_option("--format", options->format,
                  "bvh = BioVision Hierarchy; amc = AMC with its ASF (see --out-asf); csv = per "
                  "frame the channels, the root and every bone tip. Default: from --out's "
                  "extension")
      ->check(CLI::IsMember({"bvh", "amc", "csv"}));
  add_mode_option(*app, options->mode);
  auto* cycles =
      app->add_option("--cycles", options->cycles, "loop: this many loop periods (default 1)");
  app->add_option("--seconds", options->seconds, "loop: this many seconds instead of --cycles")
      ->excludes(cycles);
  app->add_option("--rate", options->rate,
                  "Frames per second written: frame i is the pose at i / rate (default: the "
                  "clip's frame rate)");
  app->add_option("--out", options->out_path, "The file to write")->required();
  app->add_option("--out-asf", options->out_asf_path,
                  "amc: where the ASF goes (default: --out with the extension .asf)");
  return {app, [&global, options] { return run_export(global, *options); }};
}

}  // namespace mocap::ctl
