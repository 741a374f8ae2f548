#pragma once
// 8-bit RGBA images (sRGB-encoded, rows top to bottom) and PNG files.

#include <cstdint>
#include <string>
#include <vector>

namespace mpscave::render {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  ///< width * height * 4, row 0 at the top

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<std::size_t>(w) * h * 4, 0) {}
  std::uint8_t* pixel(int x, int y) { return &rgba[(static_cast<std::size_t>(y) * width + x) * 4]; }
  const std::uint8_t* pixel(int x, int y) const {
    return &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
  }
};

/// Writes a PNG (RGBA, 8 bits per channel), atomically. Throws std::runtime_error naming the file.
void writePng(const Image& image, const std::string& path);
/// Reads a PNG as RGBA8 (grey, palette and 16-bit files are converted). Throws std::runtime_error.
Image readPng(const std::string& path);

struct ImageComparison {
  bool sameSize = false;
  std::size_t differing = 0;  ///< pixels with a channel off by more than the tolerance
  double differingFraction = 1.0;
  int maxDifference = 255;  ///< largest channel difference
  Image difference;         ///< |a - b| per channel, scaled x4 for visibility, alpha opaque
};

/// Per-channel comparison: a pixel differs when any channel is off by more than `tolerance`.
ImageComparison compareImages(const Image& a, const Image& b, int tolerance);

}  // namespace mpscave::render
