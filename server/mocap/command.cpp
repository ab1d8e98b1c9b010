#include "command.hpp"

namespace mocap::cli {

void add_clip_files(CLI::App& app, std::string& asf_path, std::string& amc_path) {
  app.add_option("skeleton", asf_path, "ASF skeleton file, or a BVH file (then no motion file)")
      ->required();
  app.add_option("motion", amc_path, "AMC motion file (none after a BVH file)");
}

void add_fps_option(CLI::App& app, double& fps) {
  app.add_option("--fps", fps,
                 "Frame rate of the AMC (frame i is at i / fps); a BVH file gives its own")
      ->capture_default_str();
}

void add_json_flag(CLI::App& app, bool& json, const std::string& what) {
  app.add_flag("--json", json, what);
}

void add_quiet_flag(CLI::App& app, bool& quiet) {
  app.add_flag("-q,--quiet", quiet,
               "No progress line on stderr (it is drawn only when stderr is a terminal)");
}

}  // namespace mocap::cli
