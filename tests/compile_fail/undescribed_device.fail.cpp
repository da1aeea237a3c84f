// expect: this constraint type has no description
// A constraint type written by hand (evaluate() and masks, no shape) runs on the CPU paths; the
// device batch derives a constraint's OpenCL C from its description and must refuse it in words.
#include <mbkin/mbkin.hpp>
#include <mbkin/opencl/batch_source.hpp>

using namespace mbkin;

template <class BI, class BJ>
class HandWritten : public ConstraintBase<HandWritten<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 6;
  static constexpr const char* kKind = "HandWritten";
  HandWritten(BI, BJ) {}
  void evaluate(const BodyState&, const BodyState& j, double, unsigned flags, ConstraintRows<6>& out) const {
    if (flags & kEvalPhi) out.phi << j.r, j.phi;
    if (flags & kEvalJacobian) out.Jj.setIdentity();
  }
  static const char* equationName(int) { return "lock"; }
};

int main() {
  constexpr Ground ground;
  constexpr Body<0> b;
  auto sys = makeSystem(HandWritten(ground, b));
  std::vector<double> numbers;
  opencl::batchGeometry(sys, numbers);
}
