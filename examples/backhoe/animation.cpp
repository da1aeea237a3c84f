// animation.html for the backhoe example (see animation.hpp for why this is a unit of its own).
#include "animation.hpp"

#include <array>
#include <utility>

#include <mbkin/io/animation.hpp>

namespace mbkin::backhoe {

std::string builtThreeJsDirectory() { return MBKIN_THREE_JS_DIR; }

std::string writeAnimation(const std::filesystem::path& file, const DiggingBackhoe& sys, const std::vector<State>& steps,
                           const SolveReport& report) {
  io::AnimationScene scene = io::animationScene(sys, "backhoe excavator: digging cycle");
  for (int b = 0; b < kBodies; ++b) scene.bodies[static_cast<std::size_t>(b)].name = kBodyNames[static_cast<std::size_t>(b)];
  scene.traces.push_back(io::AnimationTrace{"bucket tip", bucket.kId, inBody(geometry::kTip)});
  scene.plots = {{"bucket tip", "m", {"x", "y", "z"}},
                 {"cylinder lengths", "m", {"boom", "arm", "bucket"}},
                 {"joint angles", "rad", {"boom", "arm", "bucket"}}};
  io::AnimationWriter anim(std::move(scene));
  for (const State& s : steps) {
    const Vec3 tip = tipMotion(s).position;
    const std::array<CylinderMotion, 3> c = cylinderMotions(s);
    const JointAngles a = jointAngles(s.q);
    const double values[9] = {tip.x(), tip.y(), tip.z(), c[0].length, c[1].length, c[2].length, a.boom, a.arm, a.bucket};
    anim.addStep(sys, s.t, s.q, values);
  }
  if (!report) anim.setFailure(report.t, report.message);
  try {
    anim.write(file, io::threeJsDirectory());
  } catch (const io::AnimationError& e) {
    return e.what();
  }
  return "";
}

}  // namespace mbkin::backhoe
