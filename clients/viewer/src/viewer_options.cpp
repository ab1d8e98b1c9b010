#include "viewer_options.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>

namespace mocap::viewer {

std::pair<int, int> parse_size(const std::string& text) {
  const auto fail = [&]() -> std::pair<int, int> {
    throw std::invalid_argument("--size \"" + text +
                                "\": expected WIDTHxHEIGHT with each in 16..8192");
  };
  const std::size_t x = text.find('x');
  if (x == std::string::npos) return fail();
  int width = 0;
  int height = 0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const auto w = std::from_chars(begin, begin + x, width);
  const auto h = std::from_chars(begin + x + 1, end, height);
  if (w.ec != std::errc() || w.ptr != begin + x || h.ec != std::errc() || h.ptr != end)
    return fail();
  if (width < 16 || height < 16 || width > 8192 || height > 8192) return fail();
  return {width, height};
}

std::optional<SampleMode> parse_sample_mode(const std::string& text) {
  if (text == "raw") return SampleMode::raw;
  if (text == "fit") return SampleMode::fit;
  if (text == "loop") return SampleMode::loop;
  return std::nullopt;
}

double parse_floor_height(const std::string& text) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto parsed = std::from_chars(text.data(), end, value);
  if (parsed.ec != std::errc() || parsed.ptr != end || !std::isfinite(value))
    throw std::invalid_argument("--floor \"" + text +
                                "\": expected a finite height in world units");
  return value;
}

std::optional<CompareLayout> parse_compare_layout(const std::string& text) {
  if (text == "side") return CompareLayout::side;
  if (text == "overlay") return CompareLayout::overlay;
  return std::nullopt;
}

}  // namespace mocap::viewer
