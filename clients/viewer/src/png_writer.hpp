#pragma once
// Writes 8-bit RGBA images as PNG through libpng.

#include <cstdint>
#include <filesystem>
#include <vector>

namespace mocap::viewer {

// `rgba`: width * height * 4 bytes, top row first. Throws std::runtime_error naming the file.
void write_png_rgba(const std::filesystem::path& path, int width, int height,
                    const std::vector<std::uint8_t>& rgba);

}  // namespace mocap::viewer
