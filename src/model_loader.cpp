// The model-file loader compiled once (target mbkin_model_loader, CMakeLists.txt): mbkin's own
// programs and tests that read model files define MBKIN_MODEL_SEPARATE and link this unit instead
// of compiling the loader in each of their units (include/mbkin/model/model.hpp, "Compiled once").
#define MBKIN_MODEL_IMPLEMENTATION
#include <mbkin/model/model.hpp>
