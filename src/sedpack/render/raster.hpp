// Small raster helpers for the renderer: a perceptually ordered colour map, sRGB <-> linear
// conversion, and a tiny 5x7 bitmap font for legend labels (no font files needed).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace sedpack::render_detail {

using Rgb = std::array<double, 3>;  ///< linear-light RGB in [0, 1]

/// sRGB component in [0, 1] -> linear light.
[[nodiscard]] double srgb_to_linear(double c);
/// Linear light in [0, 1] -> 8-bit sRGB (clamped, rounded).
[[nodiscard]] std::uint8_t linear_to_srgb8(double c);

/// Dark violet -> blue -> teal -> green -> yellow, monotone in lightness (a viridis-like map),
/// t clamped to [0, 1]. Returned in linear light.
[[nodiscard]] Rgb colour_map(double t);

/// 8-bit sRGB canvas the labels are drawn on.
struct Canvas {
  int width = 0;
  int height = 0;
  std::uint8_t* rgb = nullptr;  ///< width * height * 3 bytes, rows top to bottom
  void set(int i, int j, const std::array<std::uint8_t, 3>& c) const {
    if (i < 0 || j < 0 || i >= width || j >= height) return;
    std::uint8_t* p = rgb + 3 * (static_cast<long>(j) * width + i);
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
  }
  void fill_rect(int i0, int j0, int i1, int j1, const std::array<std::uint8_t, 3>& c) const {
    for (int j = j0; j < j1; ++j)
      for (int i = i0; i < i1; ++i) set(i, j, c);
  }
};

/// Glyph cell of the font: 5 x 7 dots plus one dot of spacing each way.
inline constexpr int kGlyphW = 5;
inline constexpr int kGlyphH = 7;
/// Width in pixels of a text drawn with dot size `scale`.
[[nodiscard]] int text_width(std::string_view text, int scale);
/// Draws text with its top-left corner at (i, j); each font dot is a scale x scale square.
/// Supported: digits, lower-case letters, space . - + | [ ] ( ) = / and '~' drawn as theta.
/// Unknown characters draw as a hollow box.
void draw_text(const Canvas& c, int i, int j, std::string_view text, int scale,
               const std::array<std::uint8_t, 3>& colour);

}  // namespace sedpack::render_detail
