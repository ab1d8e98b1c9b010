// `mocapctl query CLIP --mode raw|fit|loop --times t1,t2 [--kind K] [--bones ...]
//                [--format text|json|csv | --json]`

#include <iostream>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "arguments.hpp"
#include "command.hpp"
#include "json_text.hpp"
#include "pose_formats.hpp"
#include "pose_text.hpp"

namespace mocap::ctl {

namespace {

struct QueryOptions {
  std::string clip;
  std::string mode = "raw";
  std::string times;
  std::string kind = "world_tips";
  std::string bones;
  bool velocities = false;
  bool json = false;
  std::string format = "text";
};

protocol::Poses take_poses(client::Client& client, std::uint32_t id) {
  protocol::Message reply = client.wait(id);
  if (auto* poses = std::get_if<protocol::Poses>(&reply.body)) return std::move(*poses);
  throw client::ProtocolError(
      "server answered QUERY " + std::to_string(id) + " with " +
      std::string(protocol::message_type_name(protocol::message_type(reply.body))));
}

// The `mocap sample --json` shape: tips of every bone plus the root origin, both asked for in
// one pipelined round trip.
int print_sample_json(client::Client& client, const QueryOptions& options,
                      const protocol::Skeleton& skeleton, const std::vector<double>& times) {
  if (options.kind != "world_tips" || options.velocities || !options.bones.empty())
    throw UsageError(
        "--json prints the `mocap sample` shape (world tips of every bone): it "
        "cannot be combined with --kind, --bones or --velocities");
  if (!client.has_capability("query"))
    throw client::CapabilityError("server does not offer the 'query' capability");
  const protocol::QueryMode mode = parse_mode(options.mode);
  protocol::Query tips{.clip = options.clip,
                       .mode = mode,
                       .kind = protocol::PoseKind::world_tips,
                       .velocities = false,
                       .bones = {},
                       .times = times};
  protocol::Query root = tips;
  root.kind = protocol::PoseKind::world_transforms;  // x y z w, then the origin x y z
  root.bones = {0};
  const std::vector<std::uint32_t> ids = client.send_batch({std::move(tips), std::move(root)});
  const protocol::Poses tip_poses = take_poses(client, ids[0]);
  const protocol::Poses root_poses = take_poses(client, ids[1]);
  if (root_poses.layout.values_per_pose() != 7 || root_poses.values.size() != 7 * times.size())
    throw client::ProtocolError("server returned a malformed world_transforms pose for the root");
  std::vector<double> origins;
  for (std::size_t t = 0; t < times.size(); ++t)
    for (std::size_t axis = 0; axis < 3; ++axis)
      origins.push_back(root_poses.values[7 * t + 4 + axis]);
  std::cout << sample_json(skeleton, times, tip_poses, origins) << '\n';
  return kExitOk;
}

int run_query(const GlobalOptions& global, const QueryOptions& options) {
  const std::vector<double> times = parse_times(options.times, "--times");
  protocol::Query query{.clip = options.clip,
                        .mode = parse_mode(options.mode),
                        .kind = parse_kind(options.kind),
                        .velocities = options.velocities,
                        .bones = {},
                        .times = times};
  client::Client client = connect(global);
  const protocol::Skeleton skeleton = client.get_skeleton(options.clip);
  if (options.json) return print_sample_json(client, options, skeleton, times);
  if (!options.bones.empty()) query.bones = parse_bones(options.bones, skeleton);

  const protocol::Poses poses = client.query(query);
  if (poses.clip_times.size() != times.size())
    throw client::ProtocolError("server answered " + std::to_string(times.size()) + " times with " +
                                std::to_string(poses.clip_times.size()) + " poses");
  const std::size_t per_pose = poses.layout.values_per_pose();
  const auto pose_values = [&](std::size_t t) {
    return std::span<const double>(poses.values).subspan(t * per_pose, per_pose);
  };
  const OutputFormat format = parse_format(options.format);
  std::string out;
  if (format == OutputFormat::text) {
    for (std::size_t t = 0; t < poses.clip_times.size(); ++t) {
      out += "time " + format_double(times[t]) + " (sampled " + format_double(poses.clip_times[t]) +
             ")\n";
      out += format_pose_lines(skeleton, poses.layout, pose_values(t));
    }
  } else {
    const PoseFields fields(skeleton, poses.layout);
    if (format == OutputFormat::csv) out += "clip,time,clip_time," + fields.csv_header() + "\n";
    for (std::size_t t = 0; t < poses.clip_times.size(); ++t) {
      if (format == OutputFormat::csv)
        out += csv_cell(options.clip) + "," + format_double(times[t]) + "," +
               format_double(poses.clip_times[t]) + "," + fields.csv_cells(pose_values(t)) + "\n";
      else
        out += "{\"clip\": " + json_quote(options.clip) + ", \"time\": " + format_double(times[t]) +
               ", \"clip_time\": " + format_double(poses.clip_times[t]) +
               ", \"bones\": " + fields.json_bones(pose_values(t)) + "}\n";
    }
  }
  std::cout << out;
  return kExitOk;
}

}  // namespace

Command add_query_command(CLI::App& parent, const GlobalOptions& global) {
  auto options = std::make_shared<QueryOptions>();
  CLI::App* app = parent.add_subcommand("query", "Sample a clip at given times (QUERY)");
  add_clip_argument(*app, options->clip);
  add_mode_option(*app, options->mode);
  app->add_option("--times", options->times, "Comma-separated clip times in seconds")->required();
  add_kind_option(*app, options->kind);
  add_bones_option(*app, options->bones);
  app->add_flag("--velocities", options->velocities, "Also return time derivatives");
  CLI::Option* json = app->add_flag(
      "--json", options->json,
      "Print the `mocap sample --json` shape (root and bone tips, Python json spelling)");
  app->add_option("--format", options->format,
                  "text (one line per bone), json (one JSON object per pose per line) or csv "
                  "(a header row, then one row per pose); docs/clients.md names the fields")
      ->check(CLI::IsMember(kFormatNames))
      ->capture_default_str()
      ->excludes(json);
  return {app, [&global, options] { return run_query(global, *options); }};
}

}  // namespace mocap::ctl
