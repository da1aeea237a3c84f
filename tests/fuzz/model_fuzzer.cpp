// libFuzzer target for the model-file loader (mbkin/model/model.hpp): any bytes, parsed as a model
// file, must give a Model or a ModelFileError, never another exception, a crash, a hang or a
// leak; a Model that loads must then be evaluable or refuse with an mbkin::Error. Built with
// -DMBKIN_BUILD_FUZZERS=ON (clang); .ci/run runs it for a bounded time on a copy of
// tests/fuzz/model_corpus (the shipped models and test files as seeds).
#include <cstddef>
#include <cstdint>
#include <string>

#include <mbkin/model/model.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 1 << 16) return 0;  // model files are small; longer inputs only slow the search
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (bool determined : {true, false}) {
    try {
      const mbkin::Model m = mbkin::parseModel(text, "fuzz.json", determined);
      mbkin::RuntimeSystem::Data d(m.system);
      if (m.guess.size() == m.system.coordinates())
        m.system.evaluate(m.guess, m.t0, mbkin::kEvalPhi | mbkin::kEvalJacobian | mbkin::kEvalNu, d);
    } catch (const mbkin::ModelFileError&) {
      // the expected refusal
    } catch (const mbkin::Error&) {
      // an evaluation that refuses a pose (coincident points of a distance): named, not a crash
    }
  }
  return 0;
}
