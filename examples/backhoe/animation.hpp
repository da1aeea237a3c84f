// The backhoe example's animation.html writer, declared here and compiled in animation.cpp, a unit
// of its own: the viewer's writer (mbkin/io/animation.hpp) and the page it embeds would otherwise
// join main.cpp's unit, which already instantiates the solvers of three policies, and raise that
// unit's peak compile memory above the example's budget (docs/benchmarks.md, compile time).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "backhoe_model.hpp"

namespace mbkin::backhoe {

/// \brief Writes animation.html: the solved steps in 3D (the scene from the system's joint points,
///        the bodies named), the bucket tip's path, and the tip, the cylinder lengths and the joint
///        angles plotted; a failed cycle's page marks the failure.
/// \return "" when written, else why not: three.js missing is a note, as a missing gnuplot is, not
///         a failure of the run.
std::string writeAnimation(const std::filesystem::path& file, const DiggingBackhoe& sys,
                           const std::vector<State>& steps, const SolveReport& report);

/// \brief The three.js directory the example was built with (MBKIN_THREE_JS_DIR, by default
///        Debian's), which $MBKIN_THREE_JS_DIR overrides at run time; for the help text.
std::string builtThreeJsDirectory();

}  // namespace mbkin::backhoe
