#pragma once
// How wide a line of picture text is, and text wrapped to a width (private to
// src/render/). Widths are DejaVu Sans's advances (tools/font_widths.py), the
// font the PNG is drawn with and among the widest a browser substitutes, so a
// layout made from them leaves room for the text in either. Pure and thread-safe.
#include <string>
#include <vector>

namespace rrcf::picture {

// The width in pixels of `text` (UTF-8) at `size` px; a character the table
// lacks counts as a full em (bold 1.1 em), wider than any it holds but one.
double text_width(const std::string& text, double size, bool bold = false);

// `text` broken at spaces into lines of at most `width` px; a word wider than
// `width` is broken after its commas, and a piece still wider between
// characters. Never returns an empty list.
std::vector<std::string> wrap(const std::string& text, double width, double size, bool bold = false);

}  // namespace rrcf::picture
