// mbkin sweep (sweep.cpp): the batch solver over a grid or a table of driver values, times or
// geometry numbers of a model file.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <mbkin/batch/batch_solver.hpp>
#include <mbkin/system/runtime_system.hpp>

namespace mbkin_cli {

/// \brief Runs `mbkin sweep` with \p args (args[0] is "sweep"); returns the exit code.
int sweep(const std::vector<std::string>& args);

/// \brief The OpenCL device batch of a sweep (sweep_opencl.cpp, built when mbkin::opencl is).
class DeviceSweep {
 public:
  virtual ~DeviceSweep() = default;
  /// \brief The device's name.
  virtual std::string name() const = 0;
  /// \brief Solves \p in, pose k on (*variants)[k] when \p variants is given.
  virtual mbkin::BatchResult solve(const mbkin::BatchInputs& in, const std::vector<mbkin::RuntimeSystem>* variants) = 0;
};

/// \brief The device batch for \p system (kept by reference) on a GPU, else on any OpenCL device;
///        null, with the reason in \p error, when there is none or OpenCL was not built.
std::unique_ptr<DeviceSweep> makeDeviceSweep(const mbkin::RuntimeSystem& system, const mbkin::BatchOptions& options,
                                             std::string& error);

}  // namespace mbkin_cli
