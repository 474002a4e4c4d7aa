#pragma once
// printf-style text for messages, shared by every stage.

#include "geometry/angle.hpp"

#include <cstdio>
#include <string>

namespace freecover::detail {

/// fmt (printf, up to three double conversions) filled with a, b, c; at most 511 characters.
inline std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0) {
  char text[512];
  std::snprintf(text, sizeof text, fmt, a, b, c);
  return text;
}

/// "12.3 deg": the angle rad in degrees with `decimals` digits after the point.
inline std::string format_deg(double rad, int decimals) {
  char text[48];
  std::snprintf(text, sizeof text, "%.*f deg", decimals, degrees(rad));
  return text;
}

}  // namespace freecover::detail
