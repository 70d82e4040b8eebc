#pragma once
// Text helpers shared by the domains' SVG drawings (navigation map, tabletop).

#include <cstdio>
#include <string>

namespace cred::svg {

// Escapes XML's special characters for text and attribute values.
inline std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// A coordinate in pixels with one decimal: enough for a drawing, short files.
inline std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f", v);
  return buffer;
}

}  // namespace cred::svg
