#pragma once
/// \file
/// \brief Byte counts in messages and on command lines: the resource guards (the storing
///        KinematicSolver::simulate, the model loader, the example and the mbkin tool) state their
///        estimates and take their limits in these units (docs/robustness.md, "Resource guards").

#include <cctype>
#include <cmath>
#include <cstdio>
#include <string>

namespace mbkin {

/// \brief One kibibyte, mebibyte, gibibyte (the units of every limit: "4G" is 4 GiB).
inline constexpr double kKiB = 1024.0;
inline constexpr double kMiB = 1024.0 * kKiB;  ///< \copydoc kKiB
inline constexpr double kGiB = 1024.0 * kMiB;  ///< \copydoc kKiB

/// \brief \p bytes in the largest binary unit that keeps it at 1 or more, three digits: "16.8 GiB",
///        "512 MiB", "7.81 KiB", "100 bytes" (an estimate, so no more digits than it has).
inline std::string formatBytes(double bytes) {
  char buf[48];
  if (!std::isfinite(bytes)) return "an unbounded number of bytes";
  if (bytes >= kGiB)
    std::snprintf(buf, sizeof buf, "%.3g GiB", bytes / kGiB);
  else if (bytes >= kMiB)
    std::snprintf(buf, sizeof buf, "%.3g MiB", bytes / kMiB);
  else if (bytes >= kKiB)
    std::snprintf(buf, sizeof buf, "%.3g KiB", bytes / kKiB);
  else
    std::snprintf(buf, sizeof buf, "%.0f bytes", bytes);
  return buf;
}

/// \brief Reads a byte count: a number 0 or more, optionally followed by K, M, G or T (binary: KiB,
///        MiB, GiB, TiB; "KiB" and "k" too) and an optional "B": "2G", "512M", "1.5GiB", "1000000".
/// \return false (\p bytes unchanged) for anything else, a negative or non-finite number included
inline bool parseByteCount(const std::string& text, double& bytes) {
  // digits with at most one '.', read here rather than by strtod, whose decimal point is the locale's
  double x = 0.0, scale = 0.0;
  std::size_t i = 0, digits = 0;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '.' && scale == 0.0) {
      scale = 1.0;
    } else if (std::isdigit(static_cast<unsigned char>(c))) {
      ++digits;
      if (scale == 0.0) {
        x = 10.0 * x + (c - '0');
      } else {
        scale *= 0.1;
        x += scale * (c - '0');
      }
    } else {
      break;
    }
  }
  if (digits == 0) return false;
  std::string unit = text.substr(i);
  if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();
  if (unit.size() == 2 && (unit[1] == 'i' || unit[1] == 'I')) unit.pop_back();
  if (unit.size() > 1) return false;
  if (!unit.empty()) {
    switch (unit[0]) {
      case 'k': case 'K': x *= kKiB; break;
      case 'm': case 'M': x *= kMiB; break;
      case 'g': case 'G': x *= kGiB; break;
      case 't': case 'T': x *= 1024.0 * kGiB; break;
      default: return false;
    }
  }
  if (!std::isfinite(x) || x < 0.0) return false;
  bytes = x;
  return true;
}

}  // namespace mbkin
