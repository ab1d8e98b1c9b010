#include "config_library.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <system_error>
#include <variant>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "config_fields.hpp"
#include "mocap/motion/bvh.hpp"

namespace mocap::daemon {
namespace {

using namespace config_fields;

bool has_extension(const std::filesystem::path& file, std::string_view extension) {
  const std::string ext = file.extension().string();
  return std::equal(ext.begin(), ext.end(), extension.begin(), extension.end(), [](char a, char b) {
    return std::tolower(static_cast<unsigned char>(a)) == b;
  });
}

// One folder's files, as the pairing rule needs them.
struct Folder {
  std::vector<std::filesystem::path> motions;              // .amc and .bvh
  std::map<std::string, std::filesystem::path> skeletons;  // .asf by stem
};

// The ASF an AMC is served with (see scan_library), or why there is none.
std::variant<std::filesystem::path, std::string> pair_skeleton(const std::filesystem::path& amc,
                                                               const Folder& folder) {
  const std::string stem = amc.stem().string();
  if (const auto same = folder.skeletons.find(stem); same != folder.skeletons.end())
    return same->second;
  if (const std::size_t cut = stem.find('_'); cut != std::string::npos && cut > 0)
    if (const auto prefix = folder.skeletons.find(stem.substr(0, cut));
        prefix != folder.skeletons.end())
      return prefix->second;
  if (folder.skeletons.size() == 1) return folder.skeletons.begin()->second;
  if (folder.skeletons.empty()) return std::string("no .asf skeleton in its folder");
  return fmt::format(
      "{} .asf skeletons in its folder and none is {}.asf or its prefix before '_': which one "
      "is meant is ambiguous",
      folder.skeletons.size(), stem);
}

class Scanner {
 public:
  explicit Scanner(const LibrarySettings& settings) : settings_(settings) {}

  LibraryScan run() {
    std::error_code error;
    if (!std::filesystem::is_directory(settings_.path, error))
      throw ConfigError(fmt::format("{}: {} is not a readable folder{}", settings_.origin,
                                    settings_.path.string(),
                                    error ? ": " + error.message() : std::string()));
    visit(settings_.path, true);
    std::sort(scan_.clips.begin(), scan_.clips.end(),
              [](const ClipSpec& a, const ClipSpec& b) { return a.name < b.name; });
    drop_name_clashes();
    if (scan_.clips.empty())
      throw ConfigError(fmt::format("{}: {} holds no servable .amc or .bvh file ({} skipped)",
                                    settings_.origin, settings_.path.string(),
                                    scan_.skipped.size()));
    for (const SkippedFile& skipped : scan_.skipped)
      spdlog::warn("library: skipped {}: {}", skipped.file.string(), skipped.why);
    return std::move(scan_);
  }

 private:
  void skip(const std::filesystem::path& file, std::string why) {
    scan_.skipped.push_back({file, std::move(why)});
  }

  void visit(const std::filesystem::path& dir, bool top) {
    std::error_code error;
    std::filesystem::directory_iterator it(dir, error);
    if (error) {
      if (top)
        throw ConfigError(
            fmt::format("{}: cannot read {}: {}", settings_.origin, dir.string(), error.message()));
      return skip(dir, "cannot read the folder: " + error.message());
    }
    Folder folder;
    std::vector<std::filesystem::path> subfolders;
    for (; it != std::filesystem::directory_iterator(); it.increment(error)) {
      const std::filesystem::directory_entry& entry = *it;
      std::error_code kind_error;
      // Not followed: a symlinked folder could loop back.
      if (entry.is_directory(kind_error) && !entry.is_symlink(kind_error)) {
        subfolders.push_back(entry.path());
      } else if (entry.is_regular_file(kind_error)) {
        const std::filesystem::path& file = entry.path();
        if (has_extension(file, ".asf"))
          folder.skeletons.emplace(file.stem().string(), file);
        else if (has_extension(file, ".amc") || motion::is_bvh_path(file))
          folder.motions.push_back(file);
      }
    }
    if (error) skip(dir, "the folder could not be read to its end: " + error.message());
    for (const std::filesystem::path& file : folder.motions) add_motion(file, folder);
    for (const std::filesystem::path& sub : subfolders) visit(sub, false);
  }

  void add_motion(const std::filesystem::path& file, const Folder& folder) {
    ClipSpec clip;
    clip.name = file.lexically_relative(settings_.path).replace_extension().generic_string();
    if (const auto problem = clip_name_problem(clip.name))
      return skip(file, "its clip name " + *problem);
    clip.motion = file;
    clip.origin = fmt::format("{} ({})", file.string(), settings_.origin);
    clip.fps = settings_.fps;
    clip.fit_tolerance = settings_.fit_tolerance;
    clip.loop = settings_.loop;
    clip.skip_on_error = true;
    if (!motion::is_bvh_path(file)) {
      auto skeleton = pair_skeleton(file, folder);
      if (auto* why = std::get_if<std::string>(&skeleton)) return skip(file, std::move(*why));
      clip.skeleton = std::get<std::filesystem::path>(std::move(skeleton));
    }
    scan_.clips.push_back(std::move(clip));
  }

  // walk.amc and walk.bvh in one folder would both be "walk": neither is served.
  void drop_name_clashes() {
    std::vector<ClipSpec> kept;
    for (std::size_t i = 0; i < scan_.clips.size();) {
      std::size_t end = i + 1;
      while (end < scan_.clips.size() && scan_.clips[end].name == scan_.clips[i].name) ++end;
      if (end - i == 1) {
        kept.push_back(std::move(scan_.clips[i]));
      } else {
        for (std::size_t k = i; k < end; ++k)
          skip(scan_.clips[k].motion, fmt::format("{} library files share its clip name \"{}\"",
                                                  end - i, printable_text(scan_.clips[i].name)));
      }
      i = end;
    }
    scan_.clips = std::move(kept);
  }

  const LibrarySettings& settings_;
  LibraryScan scan_;
};

}  // namespace

LibrarySettings parse_library_table(const std::string& file, const std::filesystem::path& base,
                                    const toml::table& table) {
  LibrarySettings library;
  bool has_path = false;
  for (auto&& [key, node] : table) {
    const std::string name = "library." + std::string(key.str());
    if (key == "path") {
      const std::string text = require_string(file, node, name);
      if (text.empty()) fail_at(file, node, name, "must name a folder");
      const std::filesystem::path path(text);
      library.path = path.is_relative() && !base.empty() ? base / path : path;
      library.origin = where(file, node.source()) + ": " + name;
      has_path = true;
    } else if (key == "fps") {
      library.fps = require_clip_fps(file, node, name);
    } else if (key == "fit_tolerance") {
      library.fit_tolerance = require_fit_tolerance(file, node, name);
    } else if (key == "loop") {
      library.loop = require_loop_choice(file, node, name);
    } else {
      fail_at(file, node, name, "unknown key");
    }
  }
  if (!has_path)
    throw ConfigError(fmt::format("{}: library.path: missing (the [library] table needs a folder)",
                                  where(file, table.source())));
  return library;
}

LibraryScan scan_library(const LibrarySettings& settings) { return Scanner(settings).run(); }

}  // namespace mocap::daemon
