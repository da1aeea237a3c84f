#pragma once
/// \file
/// \brief The conformance suite in one call: checkConformance(rnd, make) proves a constraint type on
///        every path it supports (docs/extending.md).
///
///  - the C++ form, fdtest::checkRandomConstraints(): Phi_q, nu and gamma against finite differences
///    of its own Phi at fdtest::kPoses random data sets and motions, each flag alone, the masks
///    against the evaluated entries, the kernel System evaluates it through;
///  - the device form, devtest::checkDeviceForm(): with mbkin::opencl, the generated OpenCL C on the
///    CPU OpenCL device (PoCL) against the C++ form (Phi, every entry of Phi_q, nu, gamma to 1e-13
///    relative) at devtest::kDevicePoses random motions. Without an OpenCL device it ends the test
///    with code 77, which CTest reports as skipped: a type is never reported as conforming unchecked.
///
/// Call it once per body pairing (fdtest::forEachPairing) and Euler sequence.

#include "device_conformance.hpp"
#include "finite_difference.hpp"

namespace mbkin::fdtest {

/// \brief Checks the constraints that \p make(rnd) builds with fresh random data, on every path.
template <class Make>
void checkConformance(Random& rnd, Make&& make) {
  checkRandomConstraints(rnd, make);
  devtest::checkDeviceForm(make(rnd), rnd);
}

}  // namespace mbkin::fdtest
