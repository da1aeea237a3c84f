// The OpenCL device batch of `mbkin sweep` (a unit of its own: the device generator is the largest
// part of the command's compile, and it is built only when mbkin::opencl is).

#include "sweep.hpp"

#include <mbkin/opencl/batch.hpp>

namespace mbkin_cli {

namespace {

class OpenCLSweep : public DeviceSweep {
 public:
  OpenCLSweep(const mbkin::RuntimeSystem& system, const mbkin::opencl::DeviceSelector& selector,
              const mbkin::BatchOptions& options)
      : solver_(system, selector, options) {}
  std::string name() const override { return solver_.runtime().info().name; }
  mbkin::BatchResult solve(const mbkin::BatchInputs& in, const std::vector<mbkin::RuntimeSystem>* variants) override {
    return variants ? solver_.solve(in, mbkin::BatchVariants<mbkin::RuntimeSystem>(*variants)) : solver_.solve(in);
  }

 private:
  mutable mbkin::opencl::DeviceBatchSolver<mbkin::RuntimeSystem> solver_;
};

}  // namespace

std::unique_ptr<DeviceSweep> makeDeviceSweep(const mbkin::RuntimeSystem& system, const mbkin::BatchOptions& options,
                                             std::string& error) {
  try {
    mbkin::opencl::DeviceSelector selector = mbkin::opencl::DeviceSelector::gpu();
    selector.fallback = mbkin::opencl::Fallback::AnyType;  // PoCL on the CPU where there is no GPU
    return std::make_unique<OpenCLSweep>(system, selector, options);
  } catch (const mbkin::Error& e) {
    error = e.what();
    return nullptr;
  }
}

}  // namespace mbkin_cli
