#include "png_writer.hpp"

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include <png.h>

namespace mocap::viewer {

namespace {

struct FileCloser {
  void operator()(std::FILE* file) const { std::fclose(file); }
};

[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
  // libpng's error callback must not return: keep the message and jump back to the setjmp in
  // write_png_rgba (only libpng's own C frames are skipped).
  auto* what = static_cast<std::string*>(png_get_error_ptr(png));
  *what = message;
  png_longjmp(png, 1);
}

}  // namespace

void write_png_rgba(const std::filesystem::path& path, int width, int height,
                    const std::vector<std::uint8_t>& rgba) {
  if (width <= 0 || height <= 0 ||
      rgba.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4u)
    throw std::runtime_error("PNG " + path.string() + ": pixel buffer does not match " +
                             std::to_string(width) + "x" + std::to_string(height));
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "wb"));
  if (!file) throw std::runtime_error("PNG " + path.string() + ": cannot open for writing");

  std::string error;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, on_png_error, nullptr);
  if (!png) throw std::runtime_error("PNG " + path.string() + ": out of memory");
  png_infop info = png_create_info_struct(png);
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y)
    rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(
        rgba.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width) * 4u);

  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("PNG " + path.string() + ": " +
                             (error.empty() ? "libpng failed" : error));
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(file.get()) != 0)
    throw std::runtime_error("PNG " + path.string() + ": write failed");
}

}  // namespace mocap::viewer
