#pragma once
// [library]: a clip directory served whole (docs/server.md "A clip library"). The scan turns the
// tree into ClipSpecs; files it cannot pair or name are reported and skipped, not fatal.

#include <filesystem>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "config.hpp"

namespace mocap::daemon {

// Reads the [library] table (unknown keys and bad values are located ConfigErrors).
LibrarySettings parse_library_table(const std::string& file, const std::filesystem::path& base,
                                    const toml::table& table);

struct LibraryScan {
  std::vector<ClipSpec> clips;  // sorted by name; each skip_on_error
  std::vector<SkippedFile> skipped;
};

// Walks settings.path recursively (directory symlinks not followed). Every .amc is paired with
// an .asf of its own folder: STEM.asf, else PREFIX.asf where PREFIX is the stem before its
// first '_' (CMU: 10/10.asf for 10/10_01.amc), else the folder's only .asf. Every .bvh is a clip
// on its own. Name: the path below settings.path without extension, '/' separated. Throws
// ConfigError (at settings.origin) when the folder cannot be read or holds no clip at all.
LibraryScan scan_library(const LibrarySettings& settings);

}  // namespace mocap::daemon
