// `mocap retarget SRC.asf MOTION.amc --to DST.asf [--out OUT.amc] [--json]` (or --leg-scale,
// --arm-scale, --spine-scale F instead of --to): play a motion on a skeleton with other bone
// lengths without foot skate, and report the skate before and after.

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "progress_line.hpp"
#include "retarget_clip.hpp"

namespace mocap::cli {

namespace {

struct RetargetOptions {
  std::string asf_path;
  std::string amc_path;
  std::string target_path;
  BodyScaleFlags scale;
  std::string out_path;
  std::string out_asf_path;
  std::string tracks_path;
  std::string ground_tracks_path;
  double fps = 120.0;
  bool naive = false;
  bool relax_limits = false;
  bool floor = false;
  bool json = false;
  bool quiet = false;
};

void write_file(const std::string& path, const std::string& text, const char* option) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw UsageError(std::string(option) + ": cannot write '" + path + "'");
}

const char* foot_name(int foot) { return foot == 0 ? "left" : "right"; }

// Per-frame anchor positions (naive and corrected) and planted flags, for plots.
std::string tracks_csv(const motion::RetargetResult& result, const RetargetedClip& naive,
                       const RetargetedClip& corrected) {
  const std::array<motion::LegBones, 2> legs =
      motion::find_leg_bones(corrected.clip.skeleton, motion::leg_bone_names(corrected.clip.asf));
  const motion::AmcMotion& naive_frames = naive.result.motion;
  const motion::AmcMotion& corrected_frames = corrected.result.motion;
  const auto before = motion::track_feet(naive.clip.skeleton, naive_frames, legs);
  const auto after = motion::track_feet(corrected.clip.skeleton, corrected_frames, legs);
  std::array<std::vector<int>, 2> planted{std::vector<int>(corrected_frames.frame_count, 0),
                                          std::vector<int>(corrected_frames.frame_count, 0)};
  for (const motion::ContactReport& report : result.reports)
    for (std::size_t f = report.contact.first_frame; f <= report.contact.last_frame; ++f)
      planted[static_cast<std::size_t>(report.contact.foot)][f] = 1;
  std::size_t root_ty = corrected_frames.channels_per_frame;  // none
  const auto root_dofs = corrected.clip.skeleton.bone_dofs(0);
  for (std::size_t k = 0; k < root_dofs.size(); ++k)
    if (root_dofs[k] == motion::Dof::ty) root_ty = k;
  const auto root_height = [&](const motion::AmcMotion& frames, std::size_t f) {
    return root_ty < frames.channels_per_frame ? frames.frame(f)[root_ty] : 0.0;
  };
  std::ostringstream out;
  out << "frame,left_planted,left_before_x,left_before_y,left_before_z,left_after_x,left_after_y,"
         "left_after_z,right_planted,right_before_x,right_before_y,right_before_z,right_after_x,"
         "right_after_y,right_after_z,root_before_y,root_after_y\n";
  for (std::size_t f = 0; f < corrected_frames.frame_count; ++f) {
    out << f;
    for (std::size_t side = 0; side < 2; ++side) {
      out << ',' << planted[side][f];
      for (const auto* track : {&before[side], &after[side]}) {
        const glm::dvec3 p = track->ball[f];
        out << ',' << format_double(p.x) << ',' << format_double(p.y) << ',' << format_double(p.z);
      }
    }
    out << ',' << format_double(root_height(naive_frames, f)) << ','
        << format_double(root_height(corrected_frames, f)) << '\n';
  }
  return out.str();
}

// Per foot point of one contact: slide (and the source's), penetration below the floor; and
// the clearance shortfall of the swing that follows.
void print_contact_ground(JsonWriter& json, const motion::ContactGround& ground) {
  json.key("points").begin_object();
  for (std::size_t p = 0; p < 3; ++p) {
    json.key(motion::foot_point_name(motion::kFootPoints[p])).begin_object();
    json.key("slide").value(ground.slide[p]);
    json.key("source_slide").value(ground.source_slide[p]);
    json.key("penetration").value(ground.penetration[p]);
    json.end_object();
  }
  json.end_object();
  json.key("swing").begin_object();
  json.key("first_frame").value(static_cast<std::uint64_t>(ground.swing_first));
  json.key("last_frame").value(static_cast<std::uint64_t>(ground.swing_last));
  json.key("clearance_deficit").value(ground.swing_clearance_deficit);
  json.end_object();
}

// The floor, and per foot and point: penetration, swing clearance shortfall, slide over the
// source's plant windows, distance from the source.
void print_ground(JsonWriter& json, const motion::GroundMeasure& ground) {
  json.key("ground").begin_object();
  json.key("floor").value(ground.floor);
  json.key("penetration").value(ground.penetration);
  json.key("clearance_deficit").value(ground.clearance_deficit);
  json.key("plant_slide").value(ground.plant_slide);
  json.key("source_plant_slide").value(ground.source_plant_slide);
  json.key("deviation").value(ground.deviation);
  for (std::size_t side = 0; side < 2; ++side) {
    json.key(foot_name(static_cast<int>(side))).begin_object();
    for (std::size_t p = 0; p < 3; ++p) {
      const motion::FootPointGround& figures = ground.points[side][p];
      json.key(motion::foot_point_name(motion::kFootPoints[p])).begin_object();
      json.key("penetration").value(figures.penetration);
      json.key("penetration_frame").value(static_cast<std::uint64_t>(figures.penetration_frame));
      json.key("clearance_deficit").value(figures.clearance_deficit);
      json.key("clearance_frame").value(static_cast<std::uint64_t>(figures.clearance_frame));
      json.key("plant_slide").value(figures.plant_slide);
      json.key("source_plant_slide").value(figures.source_plant_slide);
      json.key("deviation").value(figures.deviation);
      json.end_object();
    }
    json.end_object();
  }
  json.end_object();
}

// Per frame, every foot point (ankle, ball, toe) of the source, the naive retarget and the
// result, the source's planted flags and the floor, for plots of heights and planted positions.
std::string ground_tracks_csv(const LoadedMotion& source, const RetargetedClip& naive,
                              const RetargetedClip& corrected) {
  const auto legs_of = [](const motion::Clip& clip) {
    return motion::find_leg_bones(clip.skeleton, motion::leg_bone_names(clip.asf));
  };
  const std::array<motion::FootPointTracks, 3> tracks{
      motion::track_foot_points(source.clip.skeleton, source.amc, legs_of(source.clip)),
      motion::track_foot_points(naive.clip.skeleton, naive.result.motion, legs_of(naive.clip)),
      motion::track_foot_points(corrected.clip.skeleton, corrected.result.motion,
                                legs_of(corrected.clip))};
  const std::size_t frames = corrected.result.motion.frame_count;
  std::array<std::vector<int>, 2> planted{std::vector<int>(frames, 0), std::vector<int>(frames, 0)};
  for (const motion::ContactReport& report : corrected.result.reports)
    for (std::size_t f = report.contact.first_frame; f <= report.contact.last_frame; ++f)
      planted[static_cast<std::size_t>(report.contact.foot)][f] = 1;
  static constexpr std::array<const char*, 3> kForms{"source", "naive", "after"};
  std::ostringstream out;
  out << "frame,floor";
  for (std::size_t side = 0; side < 2; ++side) {
    out << ',' << foot_name(static_cast<int>(side)) << "_planted";
    for (const char* form : kForms)
      for (const motion::FootPoint point : motion::kFootPoints)
        for (const char axis : {'x', 'y', 'z'})
          out << ',' << foot_name(static_cast<int>(side)) << '_' << motion::foot_point_name(point)
              << '_' << form << '_' << axis;
  }
  out << '\n';
  for (std::size_t f = 0; f < frames; ++f) {
    out << f << ',' << format_double(corrected.result.ground.floor);
    for (std::size_t side = 0; side < 2; ++side) {
      out << ',' << planted[side][f];
      for (const motion::FootPointTracks& form : tracks)
        for (std::size_t p = 0; p < 3; ++p)
          for (int axis = 0; axis < 3; ++axis) out << ',' << format_double(form[side][p][f][axis]);
    }
    out << '\n';
  }
  return out.str();
}

// What the scale flags changed: the factor of every part (1: as the source) and of every bone.
void print_scaled(JsonWriter& json, const std::vector<motion::BoneLengthScale>& scaled,
                  const motion::BodyScale& factors) {
  json.key("scaled").begin_object();
  json.key("legs").value(factors.legs);
  json.key("arms").value(factors.arms);
  json.key("spine").value(factors.spine);
  json.key("bones").begin_object();
  for (const motion::BoneLengthScale& bone : scaled) json.key(bone.bone).value(bone.factor);
  json.end_object();
  json.end_object();
}

void print_json(const RetargetOptions& options, const LoadedMotion& source,
                const motion::RetargetResult& result, double mm_per_unit) {
  JsonWriter json;
  json.begin_object();
  json.key("source").value(options.asf_path);
  json.key("motion").value(options.amc_path.empty() ? options.asf_path : options.amc_path);
  json.key("target").value(options.target_path.empty() ? options.scale.label()
                                                       : options.target_path);
  if (options.scale.any())
    print_scaled(json, motion::body_scale_bones(source.clip.asf, options.scale.factors()),
                 options.scale.factors());
  json.key("corrected").value(!options.naive);
  json.key("mm_per_unit").value(mm_per_unit);
  json.key("root_scale").value(result.root_scale);
  json.key("hip_height").begin_object();
  json.key("source").value(result.source_hip_height);
  json.key("target").value(result.target_hip_height);
  json.end_object();
  json.key("leg_length").begin_object();
  json.key("source").value(result.source_leg_length);
  json.key("target").value(result.target_leg_length);
  json.end_object();
  json.key("ground_height").value(result.contacts.ground_height);
  double worst_before = 0.0, worst_after = 0.0;
  std::vector<std::size_t> unreachable;
  json.key("contacts").begin_array();
  for (std::size_t i = 0; i < result.reports.size(); ++i) {
    const motion::ContactReport& report = result.reports[i];
    worst_before = std::max(worst_before, report.slide_before);
    worst_after = std::max(worst_after, report.slide_after);
    unreachable.insert(unreachable.end(), report.unreachable_frames.begin(),
                       report.unreachable_frames.end());
    json.begin_object();
    json.key("foot").value(foot_name(report.contact.foot));
    json.key("first_frame").value(static_cast<std::uint64_t>(report.contact.first_frame));
    json.key("last_frame").value(static_cast<std::uint64_t>(report.contact.last_frame));
    json.key("anchor").value(motion::contact_point_name(report.contact.anchor));
    json.key("source_slide").value(report.source_slide);
    json.key("slide_before").value(report.slide_before);
    json.key("slide_after").value(report.slide_after);
    json.key("slide_before_mm").value(report.slide_before * mm_per_unit);
    json.key("slide_after_mm").value(report.slide_after * mm_per_unit);
    json.key("max_pin_error").value(report.max_pin_error);
    json.key("max_ik_error").value(report.max_ik_error);
    json.key("unreachable_frames").begin_array();
    for (const std::size_t f : report.unreachable_frames) json.value(static_cast<std::uint64_t>(f));
    json.end_array();
    // What the unreachable frames got: the pose closest to the pin that the rounds found
    // (held-foot root rounds, then least-change IK), within the ASF limits or past them.
    json.key("unreachable_handling")
        .value(report.unreachable_frames.empty() ? "none"
               : options.relax_limits
                   ? "closest reach, femur and foot limits relaxed (limits_relaxed)"
                   : "closest reach within the ASF limits (max_pin_error)");
    if (i < result.ground.contacts.size()) print_contact_ground(json, result.ground.contacts[i]);
    json.end_object();
  }
  json.end_array();
  print_ground(json, result.ground);
  json.key("swing_lift").begin_object();
  json.key("frames").value(static_cast<std::uint64_t>(result.lifted_frames));
  json.key("max_lift").value(result.max_swing_lift);
  json.key("max_toe_turn").value(result.max_swing_pitch);
  json.end_object();
  json.key("max_slide_before").value(worst_before);
  json.key("max_slide_after").value(worst_after);
  json.key("max_slide_before_mm").value(worst_before * mm_per_unit);
  json.key("max_slide_after_mm").value(worst_after * mm_per_unit);
  json.key("max_angle_change").begin_object();
  json.key("value").value(result.max_angle_change);
  json.key("bone").value(result.max_angle_bone);
  json.key("dof").value(motion::dof_name(result.max_angle_dof));
  json.key("frame").value(static_cast<std::uint64_t>(result.max_angle_frame));
  json.end_object();
  json.key("max_step").begin_object();
  json.key("source").value(result.source_max_step);
  json.key("result").value(result.result_max_step);
  json.key("bone").value(result.max_step_bone);
  json.key("dof").value(motion::dof_name(result.max_step_dof));
  json.key("frame").value(static_cast<std::uint64_t>(result.max_step_frame));
  json.end_object();
  json.key("max_root_shift").value(result.max_root_shift);
  json.key("max_root_drop").value(result.max_root_drop);
  json.key("max_root_raise").value(result.max_root_raise);
  json.key("softened_frames").value(static_cast<std::uint64_t>(result.softened_frames.size()));
  json.key("displacement_levels").value(static_cast<std::uint64_t>(result.displacement_levels));
  json.key("rounds").value(result.rounds);
  json.key("limits").begin_array();
  for (const motion::LimitReport& limit : result.limits) {
    json.begin_object();
    json.key("bone").value(limit.bone);
    json.key("frames").value(static_cast<std::uint64_t>(limit.frames));
    json.key("first_frame").value(static_cast<std::uint64_t>(limit.first_frame));
    json.end_object();
  }
  json.end_array();
  // Frames solved past the femur/foot limits, and the most a dof went past them.
  json.key("limits_relaxed").begin_object();
  json.key("frames").value(static_cast<std::uint64_t>(result.relaxed_frames));
  json.key("femur_excess").value(result.femur_limit_excess);
  json.key("foot_excess").value(result.foot_limit_excess);
  json.end_object();
  json.key("unreachable_frames").begin_array();
  for (const std::size_t f : unreachable) json.value(static_cast<std::uint64_t>(f));
  json.end_array();
  json.end_object();
  std::cout << json.str() << '\n';
}

void print_text(const RetargetOptions& options, const motion::RetargetResult& result,
                double mm_per_unit) {
  std::ostringstream out;
  if (options.scale.any()) out << "target: the source skeleton, " << options.scale.label() << '\n';
  out << "root scale " << format_double(result.root_scale) << " (hip height "
      << format_double(result.source_hip_height) << " -> "
      << format_double(result.target_hip_height) << "), " << result.reports.size() << " contacts\n";
  for (const motion::ContactReport& report : result.reports) {
    out << "  " << foot_name(report.contact.foot) << " frames " << report.contact.first_frame << "-"
        << report.contact.last_frame << " (" << motion::contact_point_name(report.contact.anchor)
        << "): slide " << format_double(report.slide_before * mm_per_unit) << " mm -> "
        << format_double(report.slide_after * mm_per_unit) << " mm";
    if (!report.unreachable_frames.empty())
      out << ", unreachable at " << report.unreachable_frames.size() << " frames (best "
          << format_double(report.max_pin_error) << " units, IK alone "
          << format_double(report.max_ik_error) << ")";
    out << '\n';
  }
  out << "max joint-angle change " << format_double(result.max_angle_change) << " ("
      << result.max_angle_bone << "." << motion::dof_name(result.max_angle_dof) << ", frame "
      << result.max_angle_frame << "); max frame step " << format_double(result.result_max_step)
      << " (source " << format_double(result.source_max_step) << "); root moved up to "
      << format_double(result.max_root_shift) << " units (lowered "
      << format_double(result.max_root_drop) << ", raised " << format_double(result.max_root_raise)
      << ")\n";
  for (const motion::LimitReport& limit : result.limits)
    out << "limit binds: " << limit.bone << " at " << limit.frames << " frames (first "
        << limit.first_frame << ")\n";
  if (result.relaxed_frames > 0)
    out << "limits relaxed at " << result.relaxed_frames << " planted frames (femur up to "
        << format_double(result.femur_limit_excess) << ", foot up to "
        << format_double(result.foot_limit_excess) << " past the ASF limits)\n";
  std::cout << out.str();
}

// ASF or AMC text of a skeleton as those files name it (a BVH root becomes "root"); what they
// cannot hold (another bone named "root", names with whitespace) is a UsageError at `option`.
template <typename Write>
std::string asf_amc_text(const char* option, const Write& write) {
  try {
    return write();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string(option) + ": cannot write ASF/AMC: " + e.what());
  }
}

int run_retarget(const RetargetOptions& options) {
  if (options.target_path.empty() != options.scale.any())
    throw UsageError(
        "give exactly one of --to DST.asf and the scale flags (--leg-scale F, --arm-scale F, "
        "--spine-scale F, combinable)");
  options.scale.check();
  const LoadedMotion source = load_motion(options.asf_path, options.amc_path, options.fps);
  const LoadedSkeleton target = options.target_path.empty()
                                    ? body_scaled_skeleton(source.clip, options.scale)
                                    : load_skeleton(options.target_path);
  if (!options.out_asf_path.empty())
    write_file(options.out_asf_path,
               asf_amc_text("--out-asf",
                            [&] { return motion::write_asf(motion::asf_for_writing(target.asf)); }),
               "--out-asf");
  const double mm_per_unit = 25.4 / target.asf.units.length;
  ProgressLine progress(options.quiet);
  const RetargetedClip retargeted =
      retarget_loaded_clip(source, target, source.clip.origin.fps, !options.naive,
                           options.relax_limits, progress.callback(), options.floor);
  progress.finish();
  if (!options.out_path.empty())
    write_file(options.out_path,
               asf_amc_text("--out",
                            [&] {
                              return motion::write_amc(
                                  retargeted.result.motion,
                                  motion::asf_for_writing(retargeted.clip.asf));
                            }),
               "--out");
  if (!options.tracks_path.empty() || !options.ground_tracks_path.empty()) {
    const RetargetedClip naive =
        retarget_loaded_clip(source, target, source.clip.origin.fps, false);
    if (!options.tracks_path.empty())
      write_file(options.tracks_path, tracks_csv(retargeted.result, naive, retargeted), "--tracks");
    if (!options.ground_tracks_path.empty())
      write_file(options.ground_tracks_path, ground_tracks_csv(source, naive, retargeted),
                 "--ground-tracks");
  }
  if (options.json)
    print_json(options, source, retargeted.result, mm_per_unit);
  else
    print_text(options, retargeted.result, mm_per_unit);
  return kExitOk;
}

}  // namespace

Command add_retarget_command(CLI::App& parent) {
  auto options = std::make_shared<RetargetOptions>();
  CLI::App* app = parent.add_subcommand(
      "retarget",
      "Play a motion on a skeleton with other bone lengths, keeping planted feet planted");
  add_clip_files(*app, options->asf_path, options->amc_path);
  app->add_option("--to", options->target_path,
                  "Target ASF skeleton: the same bones and dofs, other lengths");
  add_body_scale_options(*app, options->scale);
  app->add_option("--out", options->out_path, "Write the corrected motion as AMC for the target");
  app->add_option("--out-asf", options->out_asf_path, "Write the target skeleton as ASF");
  app->add_option("--tracks", options->tracks_path,
                  "Write per-frame foot (ball) positions before/after and planted flags as CSV");
  app->add_option("--ground-tracks", options->ground_tracks_path,
                  "Write per-frame ankle, ball and toe positions of source, naive and corrected "
                  "motion, planted flags and the floor as CSV");
  add_fps_option(*app, options->fps);
  app->add_flag("--naive", options->naive,
                "Only scale the root translation (no foot correction), for comparison");
  app->add_flag("--relax-limits", options->relax_limits,
                "Where the femur/foot ASF limits keep a plant out of reach, solve without them "
                "(JSON limits_relaxed: frames and degrees past the limits)");
  app->add_flag("--floor", options->floor,
                "Lift swing feet to the source's floor and clearance (pitch, then hip and knee; "
                "JSON swing_lift)");
  add_json_flag(*app, options->json,
                "Print JSON: per-contact slide before/after (units and mm), angle changes");
  add_quiet_flag(*app, options->quiet);
  return {app, [options] { return run_retarget(*options); }};
}

}  // namespace mocap::cli
