// mbkin_opencl_tune: runs mbkin's built-in OpenCL tuner on one device and stores the winners in the
// tuning file (see include/mbkin/opencl/tuner.hpp).
//
//   mbkin_opencl_tune [--device=cpu|gpu|any] [--name=SUBSTRING] [--sizes=256,512,1024]
//                     [--variants=naive,rowwise,tiled,regblock] [--gemv-sizes=66,1024] [--reps=3]
//                     [--budget=SECONDS] [--max-candidates=N] [--max-seconds=S] [--precision=64|32]
//                     [--file=PATH] [--no-save] [--list-devices] [--candidates-for=cpu|gpu]
#include <mbkin/opencl/opencl.hpp>

#include "cli.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using mbkin_bench::split;

using mbkin_bench::ints;

}  // namespace

int main(int argc, char** argv) {
  using namespace mbkin::opencl;
  DeviceSelector sel;
  sel.type = DeviceType::Cpu;
  TunerOptions opt;
  Precision precision = Precision::Double;
  std::string file = TuningCache::defaultPath();
  bool save = true, list = false;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&](const char* key) { return mbkin_bench::optionValue(argv[i], key); };
      if (const char* v = value("device")) {
        const std::string t = v;
        sel.type = t == "cpu" ? DeviceType::Cpu : t == "gpu" ? DeviceType::Gpu : t == "any" ? DeviceType::Any
                                                                                           : throw std::invalid_argument("--device=" + t);
      } else if (const char* v = value("candidates-for")) {
        const std::string t = v;
        opt.candidatesFor = t == "cpu" ? DeviceType::Cpu : t == "gpu" ? DeviceType::Gpu : DeviceType::Any;
      } else if (const char* v = value("name")) {
        sel.nameContains = v;
      } else if (const char* v = value("sizes")) {
        opt.sizes = ints(v);
      } else if (const char* v = value("gemv-sizes")) {
        opt.gemvSizes = ints(v);
      } else if (const char* v = value("variants")) {
        opt.variants.clear();
        for (const auto& n : split(v)) opt.variants.push_back(parseGemmVariant(n));
      } else if (const char* v = value("reps")) {
        opt.repetitions = std::stoi(v);
      } else if (const char* v = value("budget")) {
        opt.budgetSeconds = std::stod(v);
      } else if (const char* v = value("max-candidates")) {
        opt.maxCandidates = static_cast<std::size_t>(std::stoul(v));
      } else if (const char* v = value("max-seconds")) {
        opt.maxSeconds = std::stod(v);
      } else if (const char* v = value("precision")) {
        precision = std::string(v) == "32" ? Precision::Single : Precision::Double;
      } else if (const char* v = value("file")) {
        file = v;
      } else if (a == "--no-save") {
        save = false;
      } else if (a == "--list-devices") {
        list = true;
      } else {
        std::cerr << "unknown argument " << a << "\n";
        return 2;
      }
    }
    if (list) {
      for (const auto& d : listDevices())
        std::cout << d.info.key() << " | " << toString(d.info.type) << " | " << d.info.version << " | driver "
                  << d.info.driverVersion << " | " << d.info.computeUnits << " CUs | local " << d.info.localMemSize
                  << " B | fp64 " << (d.info.fp64 ? "yes" : "no") << "\n";
      return 0;
    }
    auto rt = Runtime::shared(sel);
    Blas blas(rt, precision);
    std::cout << "device: " << rt->info().key() << " (" << rt->info().version << ", driver " << rt->info().driverVersion
              << ")\n" << std::flush;
    opt.log = [](const std::string& s) { std::cout << s << "\n" << std::flush; };
    const TunerResult r = precision == Precision::Double ? tune<double>(blas, opt) : tune<float>(blas, opt);
    std::cout << "\nwinners (kernel time, data on the device):\n";
    for (const auto& w : r.winners)
      std::printf("  %-8s n=%-5d %9.2f GFLOP/s  %s\n", w.routine.c_str(), w.n, w.gflops, formatParams(w.params).c_str());
    if (r.outOfTime) std::cout << "(the time budget ran out before every candidate was tried)\n";
    // NVIDIA's compiler reports registers and spills with -cl-nv-verbose: show them for the winners
    if (rt->info().hasExtension("cl_nv_compiler_options")) {
      std::vector<KernelParams> shown;
      for (const auto& w : r.winners) {
        if (w.routine == kGemvRoutine || std::find(shown.begin(), shown.end(), w.params) != shown.end()) continue;
        shown.push_back(w.params);
        const GemmVariant v = parseGemmVariant(w.routine);
        const char* file = v == GemmVariant::Naive ? "gemm_naive" : v == GemmVariant::Rowwise ? "gemm_rowwise"
                           : v == GemmVariant::Tiled ? "gemm_tiled" : "gemm_regblock";
        try {
          cl::Program prog = rt->program(std::string(file) + " (verbose)", std::string(kernels::find("common")) + "\n" + kernels::find(file),
                                         blas.buildOptions(w.params) + " -cl-nv-verbose");
          std::string log;
          prog.getBuildInfo(rt->device(), CL_PROGRAM_BUILD_LOG, &log);
          std::cout << "\nbuild log of " << w.routine << " " << formatParams(w.params) << ":\n" << log << "\n";
        } catch (const std::exception& e) {
          std::cout << "\n(no verbose build of " << w.routine << ": " << e.what() << ")\n";
        }
      }
    }
    if (save) {
      TuningCache cache = TuningCache::load(file);
      for (const auto& w : r.winners) cache.put(w);
      cache.save(file);
      std::cout << "saved to " << file << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "mbkin_opencl_tune: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
