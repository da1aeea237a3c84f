#pragma once
/// \file
/// \brief The device half of the conformance suite: checkDeviceForm() compares the OpenCL C form of a
///        constraint type (mbkin::opencl::denseEvaluationSource) with its C++ form on the CPU OpenCL
///        device (PoCL), at random poses.
///
/// For one constraint c it builds the one-constraint system makeRedundantSystem(AllowRedundant{}, c),
/// compiles the generated evaluation functions once behind a small kernel that runs them for P poses
/// (one work-item per pose), draws P random motions of the constraint's bodies (fdtest::randomMotion)
/// and times, and compares on every pose, quantity by quantity:
///   Phi, every entry of Phi_q (also those that are structurally zero), nu and gamma,
/// as |device - cpu| <= kDeviceTolerance (1 + max |cpu|) over that quantity's entries. The CPU side is
/// c.evaluate() with its blocks placed where the system places them. The driver values the device
/// reads come from the C++ time function, as the device batch's host step computes them (driveOf).
///
/// The kernel fills its outputs with NaN before calling the generated functions, and the buffers are
/// filled with NaN before the kernel runs: a row or entry the generated code does not write fails the
/// comparison instead of passing as a zero.
///
/// The run-time device form is checked alongside: the same system made a RuntimeSystem
/// (toRuntimeSystem), whose constraint the generator reaches through its shape type in
/// opencl::DeviceShapes, must give the very same program text; a constraint whose shape is not in
/// the list (a driver with a law of the user's own type) must be refused with a ModelError.
///
/// Without an OpenCL platform or a CPU device with double precision, or in a build without
/// mbkin::opencl (MBKIN_CONFORMANCE_OPENCL not 1), the check says so on standard output and ends the
/// process with code 77, which CTest reports as skipped (SKIP_RETURN_CODE 77): it never passes silently.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <mbkin/system/system.hpp>

#include "finite_difference.hpp"

#ifndef MBKIN_CONFORMANCE_OPENCL
#define MBKIN_CONFORMANCE_OPENCL 0
#endif

#if MBKIN_CONFORMANCE_OPENCL
#include <mbkin/opencl/batch_source.hpp>
#include <mbkin/opencl/kernel_sources.hpp>
#include <mbkin/opencl/runtime.hpp>
#include <mbkin/system/runtime_system.hpp>
#endif

namespace mbkin::devtest {

using fdtest::Motion;
using fdtest::Random;
using fdtest::Vec6;

/// \brief Relative tolerance of the device form against the C++ form (per quantity, see the file comment).
inline constexpr double kDeviceTolerance = 1e-13;
/// \brief Random poses per checked constraint, unless the caller asks for another number.
inline constexpr int kDevicePoses = 20;
/// \brief The exit code CTest reads as "skipped" (SKIP_RETURN_CODE).
inline constexpr int kSkipReturnCode = 77;

/// \brief Says why the device half cannot run here and ends the process with kSkipReturnCode.
[[noreturn]] inline void skipDeviceForms(const std::string& why) {
  std::cout << "SKIPPED: device forms not checked: " << why << std::endl;
  std::exit(kSkipReturnCode);
}

/// \brief What the device comparisons of this process have seen so far (for the summary line).
struct DeviceFormStats {
  int constraints = 0;      ///< constraints checked (one program each)
  int poses = 0;            ///< poses compared, over all of them
  double worst = 0.0;       ///< largest |device - cpu| / (1 + max |cpu|) of any quantity
  std::string worstWhere;   ///< the constraint, pose and quantity of that worst difference
};

/// \brief The process-wide statistics.
inline DeviceFormStats& deviceFormStats() {
  static DeviceFormStats s;
  return s;
}

/// \brief One line on everything compared so far: counts and the worst relative difference.
inline std::string deviceFormSummary() {
  const DeviceFormStats& s = deviceFormStats();
  std::ostringstream o;
  o << s.constraints << " constraints, " << s.poses << " poses compared on the device; worst relative difference "
    << std::setprecision(3) << std::scientific << s.worst << " (" << (s.worstWhere.empty() ? "-" : s.worstWhere)
    << ")";
  return o.str();
}

/// \brief The value, rate and second rate that driver \p c prescribes at time \p t: its shape's drive(t),
///        the C++ time function, as the device batch's host step hands it to the kernel
///        (opencl/batch.hpp, detail::driverValue).
template <class C>
TimeValue driveOf(const C& c, double t) {
  return c.shape().drive(t);
}

/// \brief The driver values of every driver equation of \p sys at \p t, 3 per equation in row order
///        (the layout of the generated functions' drv[]).
template <class Sys, std::size_t... Ks>
void driverValuesOf(const Sys& sys, double t, double* out, std::index_sequence<Ks...>) {
  int d = 0;
  const auto one = [&](const auto& c) {
    using C = std::decay_t<decltype(c)>;
    if constexpr (C::kIsDriver) {
      static_assert(C::kEquations == 1, "devtest: a driver of more than one equation");
      const TimeValue v = driveOf(c, t);
      out[3 * d] = v.f;
      out[3 * d + 1] = v.df;
      out[3 * d + 2] = v.ddf;
      ++d;
    }
  };
  (one(sys.template constraint<Ks>()), ...);
}

/// \brief One compared quantity: |device - cpu| over its entries against 1 + max |cpu|.
struct Difference {
  double error = 0.0;  ///< max |device - cpu| (infinity where the device gave a non-finite value)
  double scale = 1.0;  ///< 1 + max |cpu|
  /// \brief error / scale.
  double relative() const { return error / scale; }
};

/// \brief The difference of \p n entries of \p dev and \p cpu.
inline Difference differenceOf(const double* dev, const double* cpu, int n) {
  Difference d;
  double big = 0.0;
  for (int i = 0; i < n; ++i) {
    big = std::max(big, std::abs(cpu[i]));
    const double e = std::abs(dev[i] - cpu[i]);
    d.error = std::isfinite(dev[i]) && std::isfinite(e) ? std::max(d.error, e) : std::numeric_limits<double>::infinity();
  }
  d.scale = 1.0 + big;
  return d;
}

#if MBKIN_CONFORMANCE_OPENCL

/// \brief The kernel around the generated functions: pose p's q, qd and driver values in, its Phi,
///        dense Phi_q (row-major), nu and gamma out. The outputs start as NaN, so that an entry the
///        generated code leaves unwritten cannot pass.
inline const char* conformanceKernelText() {
  return R"mbkincl(
__kernel void mbkin_conformance(const int P, __global const double* q, __global const double* qd,
                                __global const double* drv, __global double* phi, __global double* jac,
                                __global double* nu, __global double* gamma) {
  const int p = get_global_id(0);
  if (p >= P) return;
  double lq[MBKIN_NQ], lqd[MBKIN_NQ], ld[MBKIN_ND + 1], geo[1], out[MBKIN_NE], v[MBKIN_NE * MBKIN_NQ];
  geo[0] = 0.0;
  for (int i = 0; i < MBKIN_NQ; ++i) { lq[i] = q[p * MBKIN_NQ + i]; lqd[i] = qd[p * MBKIN_NQ + i]; }
  for (int i = 0; i < MBKIN_ND; ++i) ld[i] = drv[p * MBKIN_ND + i];
  ld[MBKIN_ND] = NAN;
  for (int i = 0; i < MBKIN_NE; ++i) out[i] = NAN;
  for (int i = 0; i < MBKIN_NE * MBKIN_NQ; ++i) v[i] = NAN;
  mbkin_eval_pj(lq, ld, geo, out, v);
  for (int i = 0; i < MBKIN_NE; ++i) { phi[p * MBKIN_NE + i] = out[i]; out[i] = NAN; }
  for (int i = 0; i < MBKIN_NE * MBKIN_NQ; ++i) jac[p * MBKIN_NE * MBKIN_NQ + i] = v[i];
  mbkin_eval_nu(lq, ld, geo, out);
  for (int i = 0; i < MBKIN_NE; ++i) { nu[p * MBKIN_NE + i] = out[i]; out[i] = NAN; }
  mbkin_eval_gamma(lq, lqd, ld, geo, out);
  for (int i = 0; i < MBKIN_NE; ++i) gamma[p * MBKIN_NE + i] = out[i];
}
)mbkincl";
}

/// \brief The CPU OpenCL device with double precision (PoCL), or a visible skip (see skipDeviceForms).
inline std::shared_ptr<opencl::Runtime> conformanceDevice() {
  std::shared_ptr<opencl::Runtime> rt;
  try {
    rt = opencl::Runtime::shared(opencl::DeviceSelector::cpu());
  } catch (const opencl::Error& e) {
    if (e.kind() != opencl::ErrorKind::NoPlatform && e.kind() != opencl::ErrorKind::NoDevice) throw;
    skipDeviceForms(std::string("no OpenCL CPU device here (") + e.what() + ")");
  }
  if (!rt->info().fp64) skipDeviceForms("the OpenCL CPU device " + rt->info().key() + " has no double precision");
  return rt;
}

/// \brief The whole program text for system \p sys: kernels/batch_common.cl, the generated dense
///        evaluation functions and the conformance kernel.
template <class Sys>
std::string conformanceProgram(const Sys& sys) {
  const char* common = opencl::kernels::find("batch_common");
  if (!common) throw std::runtime_error("kernels/batch_common.cl is not embedded");
  return std::string(common) + "\n" + opencl::denseEvaluationSource(sys) + "\n" + conformanceKernelText();
}

#endif  // MBKIN_CONFORMANCE_OPENCL

/// \brief The poses of one comparison and what each side computed for them. Entry p of each array
///        belongs to pose p: q and qd kCoordinates each, drv 3 per driver equation, phi, nu and gamma
///        kEquations each, jac kEquations x kCoordinates row-major.
struct FormValues {
  int poses = 0, equations = 0, coordinates = 0, driverValues = 0;  ///< the sizes
  std::vector<double> q, qd, t, drv;                                ///< the inputs
  std::vector<double> phi, jac, nu, gamma;                          ///< the outputs

  /// \brief Inputs and outputs of \p p poses of a system of \p ne equations, \p nq coordinates and \p nd
  ///        driver values; the outputs NaN until written.
  FormValues(int p, int ne, int nq, int nd) : poses(p), equations(ne), coordinates(nq), driverValues(nd) {
    const std::size_t P = static_cast<std::size_t>(p), NE = static_cast<std::size_t>(ne),
                      NQ = static_cast<std::size_t>(nq);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    q.assign(P * NQ, 0.0);
    qd.assign(P * NQ, 0.0);
    t.assign(P, 0.0);
    drv.assign(P * static_cast<std::size_t>(nd) + 1, nan);
    phi.assign(P * NE, nan);
    jac.assign(P * NE * NQ, nan);
    nu.assign(P * NE, nan);
    gamma.assign(P * NE, nan);
  }
};

#if MBKIN_CONFORMANCE_OPENCL
/// \brief Runs the conformance kernel of \p source on the device for the inputs of \p v into the
///        outputs of \p v (one work-item per pose). A program that does not build fails the test with
///        the compiler's log and the program text.
inline void runOnDevice(const std::string& label, const std::string& source, FormValues& v) {
  const std::shared_ptr<opencl::Runtime> rt = conformanceDevice();
  cl::Kernel kernel;
  try {
    kernel = rt->kernel("mbkin_conformance", source, "-cl-std=CL1.2");
  } catch (const opencl::Error& e) {
    FAIL("the device form of " << label << " does not compile: " << e.what() << "\nprogram:\n" << source);
  }
  cl::CommandQueue& queue = rt->queue();
  const auto upload = [&](const std::vector<double>& x) {
    cl::Buffer b = rt->allocate(sizeof(double) * x.size(), CL_MEM_READ_ONLY);
    REQUIRE(queue.enqueueWriteBuffer(b, CL_TRUE, 0, sizeof(double) * x.size(), x.data()) == CL_SUCCESS);
    return b;
  };
  // the output buffers start as NaN (written from the NaN-filled host arrays)
  cl::Buffer bq = upload(v.q), bqd = upload(v.qd), bdrv = upload(v.drv);
  cl::Buffer bphi = upload(v.phi), bjac = upload(v.jac), bnu = upload(v.nu), bgamma = upload(v.gamma);
  int a = 0;
  cl_int err = kernel.setArg(a++, static_cast<cl_int>(v.poses));
  for (const cl::Buffer* b : {&bq, &bqd, &bdrv, &bphi, &bjac, &bnu, &bgamma})
    if (err == CL_SUCCESS) err = kernel.setArg(a++, *b);
  REQUIRE(err == CL_SUCCESS);
  REQUIRE(queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(static_cast<std::size_t>(v.poses)),
                                     cl::NullRange) == CL_SUCCESS);
  const auto download = [&](const cl::Buffer& b, std::vector<double>& x) {
    REQUIRE(queue.enqueueReadBuffer(b, CL_TRUE, 0, sizeof(double) * x.size(), x.data()) == CL_SUCCESS);
  };
  download(bphi, v.phi);
  download(bjac, v.jac);
  download(bnu, v.nu);
  download(bgamma, v.gamma);
}
#endif

/// \brief Compares the device's outputs \p dev with the CPU's \p cpu pose by pose and quantity by
///        quantity (see the file comment); with \p record, adds them to deviceFormStats().
inline void compareForms(const std::string& label, const FormValues& dev, const FormValues& cpu, bool record = true) {
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Map = Eigen::Map<const Eigen::VectorXd>;
  const int NE = cpu.equations, NQ = cpu.coordinates;
  DeviceFormStats scratch;
  DeviceFormStats& stats = record ? deviceFormStats() : scratch;
  ++stats.constraints;
  double worst = 0.0;
  static const char* const kNames[4] = {"phi", "Phi_q", "nu", "gamma"};
  for (int p = 0; p < cpu.poses; ++p) {
    const std::size_t e = static_cast<std::size_t>(p) * static_cast<std::size_t>(NE);
    const std::size_t j = e * static_cast<std::size_t>(NQ), c = static_cast<std::size_t>(p) * static_cast<std::size_t>(NQ);
    INFO("pose " << p << " at t = " << cpu.t[static_cast<std::size_t>(p)] << "\nq  = "
                 << Map(cpu.q.data() + c, NQ).transpose() << "\nqd = " << Map(cpu.qd.data() + c, NQ).transpose());
    const Difference d[4] = {differenceOf(dev.phi.data() + e, cpu.phi.data() + e, NE),
                             differenceOf(dev.jac.data() + j, cpu.jac.data() + j, NE * NQ),
                             differenceOf(dev.nu.data() + e, cpu.nu.data() + e, NE),
                             differenceOf(dev.gamma.data() + e, cpu.gamma.data() + e, NE)};
    for (int k = 0; k < 4; ++k) {
      const double rel = d[k].relative();
      worst = std::max(worst, rel);
      if (rel > stats.worst) {
        stats.worst = rel;
        stats.worstWhere = label + ", pose " + std::to_string(p) + ", " + kNames[k];
      }
    }
    const std::vector<double>* dv[4] = {&dev.phi, &dev.jac, &dev.nu, &dev.gamma};
    const std::vector<double>* cv[4] = {&cpu.phi, &cpu.jac, &cpu.nu, &cpu.gamma};
    for (int k = 0; k < 4; ++k) {
      INFO(kNames[k] << ": |device - cpu| = " << d[k].error << ", 1 + max |cpu| = " << d[k].scale);
      const std::size_t at = k == 1 ? j : e;
      const int rows = NE, cols = k == 1 ? NQ : 1;
      const Eigen::Map<const RowMajor> devM(dv[k]->data() + at, rows, cols), cpuM(cv[k]->data() + at, rows, cols);
      INFO(kNames[k] << " on the CPU (a row per equation):\n"
                     << std::setprecision(17) << cpuM << "\ndevice - CPU:\n" << std::setprecision(3) << (devM - cpuM));
      CHECK(d[k].error <= kDeviceTolerance * d[k].scale);
    }
  }
  stats.poses += cpu.poses;
  CAPTURE(worst);
  SUCCEED("device form of " << label << ": worst relative difference " << worst);
}

/// \brief Checks the device form of constraint \p c against its C++ form at \p poses random motions of
///        its bodies and random times in [0.2, 1.5] (see the file comment). \p c's numbers are literals
///        of the generated program, so each call compiles one program (on PoCL, about a second).
template <class C>
void checkDeviceForm(const C& c, Random& rnd, int poses = kDevicePoses) {
#if !MBKIN_CONFORMANCE_OPENCL
  (void)c;
  (void)rnd;
  (void)poses;
  skipDeviceForms("this build has no mbkin::opencl (MBKIN_CONFORMANCE_OPENCL is not 1)");
#else
  using BI = typename C::BodyI;
  using BJ = typename C::BodyJ;
  const auto sys = makeRedundantSystem(AllowRedundant{}, c);
  using Sys = std::decay_t<decltype(sys)>;
  constexpr int NQ = Sys::kCoordinates, NE = Sys::kEquations, ND = 3 * Sys::kDriverEquations;
  static_assert(NQ == 6 || NQ == 12, "devtest: a constraint between Ground, Body<0> and Body<1> only");
  const std::string label = c.label();
  INFO(label);

  // the poses: each moving body's motion (q, qd) and a time; Ground has no coordinates in the system
  FormValues cpu(poses, NE, NQ, ND);
  for (int p = 0; p < poses; ++p) {
    const std::size_t P = static_cast<std::size_t>(p);
    const Motion mi = fdtest::randomMotion<BI>(rnd), mj = fdtest::randomMotion<BJ>(rnd);
    cpu.t[P] = rnd.uniform(0.2, 1.5);
    if constexpr (!kIsGround<BI>) {
      Eigen::Map<Vec6>(cpu.q.data() + P * NQ + 6 * BI::kId) = mi.q;
      Eigen::Map<Vec6>(cpu.qd.data() + P * NQ + 6 * BI::kId) = mi.v;
    }
    if constexpr (!kIsGround<BJ>) {
      Eigen::Map<Vec6>(cpu.q.data() + P * NQ + 6 * BJ::kId) = mj.q;
      Eigen::Map<Vec6>(cpu.qd.data() + P * NQ + 6 * BJ::kId) = mj.v;
    }
    driverValuesOf(sys, cpu.t[P], cpu.drv.data() + P * ND, std::make_index_sequence<Sys::kConstraintCount>{});
  }
  FormValues dev = cpu;
  runOnDevice(label, conformanceProgram(sys), dev);
  // the run-time device form: the constraint of a RuntimeSystem gets the same text through its shape type
  if constexpr (opencl::kIsDeviceShape<typename C::Shape>) {
    CHECK(opencl::denseEvaluationSource(toRuntimeSystem(sys)) == opencl::denseEvaluationSource(sys));
  } else {
    CHECK_THROWS_AS(opencl::denseEvaluationSource(toRuntimeSystem(sys)), ModelError);
  }

  // the CPU: the constraint's own evaluate(), its blocks placed as the system places them (System
  // evaluates through the canonical twin, which gives the same numbers exactly: fdtest::checkConstraint
  // checks that; calling evaluate() directly keeps this file's instantiations, and so its compile
  // time, about half of what going through System::evaluate costs)
  for (int p = 0; p < poses; ++p) {
    const std::size_t P = static_cast<std::size_t>(p);
    const auto body = [&](const auto b) {
      using B = std::decay_t<decltype(b)>;
      if constexpr (kIsGround<B>) {
        return BodyState{};
      } else {
        return fdtest::stateOf<B>(Eigen::Map<const Vec6>(cpu.q.data() + P * NQ + 6 * B::kId),
                                  Eigen::Map<const Vec6>(cpu.qd.data() + P * NQ + 6 * B::kId));
      }
    };
    ConstraintRows<NE> rows;
    c.evaluate(body(BI{}), body(BJ{}), cpu.t[P], kEvalAll, rows);
    Eigen::Map<Eigen::Matrix<double, NE, 1>>(cpu.phi.data() + P * NE) = rows.phi;
    Eigen::Map<Eigen::Matrix<double, NE, 1>>(cpu.nu.data() + P * NE) = rows.nu;
    Eigen::Map<Eigen::Matrix<double, NE, 1>>(cpu.gamma.data() + P * NE) = rows.gamma;
    Eigen::Map<Eigen::Matrix<double, NE, NQ, Eigen::RowMajor>> jac(cpu.jac.data() +
                                                                                              P * NE * NQ);
    jac.setZero();
    if constexpr (!kIsGround<BI>) jac.template middleCols<6>(6 * BI::kId) = rows.Ji;
    if constexpr (!kIsGround<BJ>) jac.template middleCols<6>(6 * BJ::kId) = rows.Jj;
  }
  compareForms(label, dev, cpu);
#endif
}

}  // namespace mbkin::devtest
