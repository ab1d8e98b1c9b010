// `mocap synth --out DIR`: writes the synthetic skeleton and a procedural gait as ASF/AMC.

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>

#include "command.hpp"
#include "json_writer.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::cli {

namespace {

struct SynthOptions {
  std::string out_dir;
  std::string kind = "run";
  double seconds = 4.0;
  double fps = 120.0;
};

constexpr double kMaxSeconds = 3600.0;

void write_text_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw UsageError("cannot create " + path.string() + ": " + std::strerror(errno));
  file << text;
  file.close();
  if (!file) throw UsageError("cannot write " + path.string() + ": " + std::strerror(errno));
}

int run_synth(const SynthOptions& options) {
  const std::optional<motion::SynthKind> kind = motion::synth_kind_from_name(options.kind);
  if (!kind) throw UsageError("--kind must be run or walk, got '" + options.kind + "'");
  if (!std::isfinite(options.seconds) || options.seconds <= 0.0 || options.seconds > kMaxSeconds)
    throw UsageError("--seconds must be in (0, 3600], got " + format_double(options.seconds));
  if (!std::isfinite(options.fps) || options.fps < 1.0 || options.fps > 1000.0)
    throw UsageError("--fps must be in [1, 1000], got " + format_double(options.fps));

  const std::filesystem::path dir(options.out_dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("cannot create directory " + dir.string() + ": " + ec.message());
  if (!std::filesystem::is_directory(dir))
    throw UsageError("--out " + dir.string() + " is not a directory");

  const motion::AsfSkeleton skeleton = motion::make_synthetic_skeleton();
  const motion::AmcMotion amc =
      motion::make_synthetic_motion(skeleton, *kind, options.seconds, options.fps);
  const std::filesystem::path asf_path = dir / "synth.asf";
  const std::filesystem::path amc_path = dir / ("synth_" + options.kind + ".amc");
  write_text_file(asf_path, motion::write_asf(skeleton));
  write_text_file(amc_path, motion::write_amc(amc, skeleton));
  std::cout << "wrote " << asf_path.string() << " (" << skeleton.bones.size() - 1 << " bones)\n"
            << "wrote " << amc_path.string() << " (" << amc.frame_count << " frames at "
            << options.fps << " fps)\n";
  return kExitOk;
}

}  // namespace

Command add_synth_command(CLI::App& parent) {
  auto options = std::make_shared<SynthOptions>();
  CLI::App* app = parent.add_subcommand(
      "synth", "Write the synthetic skeleton (synth.asf) and a gait (synth_<kind>.amc)");
  app->add_option("--out", options->out_dir, "Output directory (created if missing)")->required();
  app->add_option("--kind", options->kind, "Gait: run or walk")
      ->check(CLI::IsMember({"run", "walk"}))
      ->capture_default_str();
  app->add_option("--seconds", options->seconds, "Clip length in seconds")->capture_default_str();
  app->add_option("--fps", options->fps, "Frames per second")->capture_default_str();
  return {app, [options] { return run_synth(*options); }};
}

}  // namespace mocap::cli
