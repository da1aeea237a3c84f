#pragma once
/// \file
/// \brief Input samples made on the OpenCL device (mbkin/batch/samples.hpp): the program with the
///        generator's one text (samplesOpenCLSource()) and two kernels, one that writes the samples
///        themselves (generateSamples(), for checking them against the CPU) and one that writes a
///        batch's driver values from them (DeviceBatchSolver::solve(const InputSamples&, ...)).

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "../batch/samples.hpp"
#include "clhpp.hpp"
#include "error.hpp"
#include "runtime.hpp"

namespace mbkin::opencl {

namespace detail {

/// \brief The sampling program: samplesOpenCLSource() and its two kernels.
///
/// `mbkin_samples` writes sample k of every slot j at out[k * slots + j]. `mbkin_batch_samples`
/// writes pose k's driver values (value, rate, second rate of each driver, \p stride a pose): a
/// driver whose value is an input slot (driverSlot[d] >= 0) gets that slot's sample and zero rates,
/// or NaN when the sample lies outside its admissible range [bounds[2d], bounds[2d+1]] (a cylinder's
/// stroke: the Newton kernel then reports the pose non-finite and the host words it); another
/// driver gets its fixed value (fixedValues, 3 a driver). Both take the poses [offset, count) of a
/// global work offset, as the Newton kernel does.
inline const std::string& samplesProgram() {
  static const std::string text = std::string(samplesOpenCLSource()) + R"CLC(
inline void mbkin_sample_params(global const double* params, int j, int* kind, double* a, double* b) {
  *kind = (int)params[3 * j];
  *a = params[3 * j + 1];
  *b = params[3 * j + 2];
}

kernel void mbkin_samples(const int count, const uint seedLo, const uint seedHi, const int slots,
                          global const double* params, global double* out) {
  const int p = get_global_id(0);
  if (p >= count) return;
  for (int j = 0; j < slots; ++j) {
    int kind;
    double a, b;
    mbkin_sample_params(params, j, &kind, &a, &b);
    out[(size_t)p * (size_t)slots + j] = mbkin_sample(seedLo, seedHi, (ulong)p, (uint)j, kind, a, b);
  }
}

kernel void mbkin_batch_samples(const int count, const uint seedLo, const uint seedHi, global const double* params,
                                const int drivers, const int stride, global const int* driverSlot,
                                global const double* fixedValues, global const double* bounds,
                                global double* drvOut) {
  const int p = get_global_id(0);
  if (p >= count) return;
  global double* out = drvOut + (size_t)p * (size_t)stride;
  for (int d = 0; d < drivers; ++d) {
    const int j = driverSlot[d];
    if (j < 0) {
      out[3 * d] = fixedValues[3 * d];
      out[3 * d + 1] = fixedValues[3 * d + 1];
      out[3 * d + 2] = fixedValues[3 * d + 2];
      continue;
    }
    int kind;
    double a, b;
    mbkin_sample_params(params, j, &kind, &a, &b);
    const double v = mbkin_sample(seedLo, seedHi, (ulong)p, (uint)j, kind, a, b);
    out[3 * d] = v >= bounds[2 * d] && v <= bounds[2 * d + 1] ? v : NAN;
    out[3 * d + 1] = 0.0;
    out[3 * d + 2] = 0.0;
  }
}
)CLC";
  return text;
}

/// \brief The distributions of \p s as the kernels read them: kind, a, b per slot (at least one entry).
inline std::vector<double> sampleParams(const InputSamples& s) {
  std::vector<double> p;
  for (const SampleDistribution& d : s.slots) {
    p.push_back(static_cast<double>(static_cast<int>(d.kind)));
    p.push_back(d.a);
    p.push_back(d.b);
  }
  if (p.empty()) p.assign(3, 0.0);
  return p;
}

/// \brief Kernel \p name of the sampling program on \p rt (built once, through the program cache).
inline cl::Kernel samplesKernel(Runtime& rt, const char* name) {
  cl::Program prog = rt.program("mbkin_samples", samplesProgram(), "-cl-std=CL1.2");
  cl_int err = CL_SUCCESS;
  cl::Kernel k(prog, name, &err);
  if (err != CL_SUCCESS) throw Error(ErrorKind::BuildFailed, std::string("the sampling program has no kernel ") + name, err);
  return k;
}

}  // namespace detail

/// \brief The samples of \p s made on the device of \p rt and read back: m x N, pose k's column
///        sample k (for checking the device's generator against fillInputs(); a batch solved from
///        \p s never reads them back).
/// \throws ModelError when \p s is not usable (checkSamples); Error when the device fails
inline Eigen::MatrixXd generateSamples(Runtime& rt, const InputSamples& s) {
  const std::string bad = checkSamples(s);
  if (!bad.empty()) throw ModelError("mbkin::opencl::generateSamples: " + bad);
  const int m = s.slotCount();
  Eigen::MatrixXd out(m, s.count);
  if (m == 0 || s.count == 0) return out;
  if (s.count > 0x7fffffff) throw Error(ErrorKind::InvalidArgument, "mbkin::opencl::generateSamples: more than 2^31 - 1 poses");
  const std::vector<double> params = detail::sampleParams(s);
  cl::Buffer bParams = rt.allocate(sizeof(double) * params.size(), CL_MEM_READ_ONLY);
  cl::Buffer bOut = rt.allocate(sizeof(double) * static_cast<std::size_t>(out.size()), CL_MEM_WRITE_ONLY);
  cl::CommandQueue& q = rt.queue();
  cl_int e = q.enqueueWriteBuffer(bParams, CL_TRUE, 0, sizeof(double) * params.size(), params.data());
  cl::Kernel k = detail::samplesKernel(rt, "mbkin_samples");
  int a = 0;
  const auto arg = [&](const auto& v) {
    if (e == CL_SUCCESS) e = k.setArg(a++, v);
  };
  arg(static_cast<cl_int>(s.count));
  arg(static_cast<cl_uint>(s.seed & 0xffffffffu));
  arg(static_cast<cl_uint>(s.seed >> 32));
  arg(static_cast<cl_int>(m));
  arg(bParams);
  arg(bOut);
  if (e == CL_SUCCESS) {
    constexpr std::size_t kLocal = 64;
    const std::size_t n = static_cast<std::size_t>(s.count);
    e = q.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange((n + kLocal - 1) / kLocal * kLocal), cl::NDRange(kLocal));
  }
  if (e == CL_SUCCESS)
    e = q.enqueueReadBuffer(bOut, CL_TRUE, 0, sizeof(double) * static_cast<std::size_t>(out.size()), out.data());
  if (e != CL_SUCCESS) throw Error(ErrorKind::Runtime, "mbkin::opencl::generateSamples: the device failed", e);
  return out;
}

}  // namespace mbkin::opencl
