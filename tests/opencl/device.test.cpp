// Device choice and the runtime on the OpenCL CPU device (PoCL in CI): by type, by name substring,
// by MBKIN_OPENCL_DEVICE; clear errors for a missing device type, a name that matches nothing, a
// device without double precision, a kernel that does not compile (with its build log) and a buffer
// the device cannot hold; an explicit fallback that says it fell back; one shared runtime per device
// with programs built once.
#include <catch2/catch.hpp>

#include <mbkin/opencl/opencl.hpp>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <string>
#include <type_traits>

using namespace mbkin::opencl;

namespace {

// Sets an environment variable for the scope of a test, then restores it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) {
      had_ = true;
      old_ = old;
    }
    if (value)
      ::setenv(name, value, 1);
    else
      ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (had_)
      ::setenv(name_, old_.c_str(), 1);
    else
      ::unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

}  // namespace

TEST_CASE("a CPU device is found by type and by a substring of its name", "[opencl]") {
  ScopedEnv env(kDeviceEnvironmentVariable, nullptr);
  const DeviceSelection cpu = selectDevice(DeviceSelector::cpu());
  CHECK(cpu.info.type == DeviceType::Cpu);
  CHECK_FALSE(cpu.fellBack);
  CHECK(cpu.info.fp64);  // PoCL has double precision; the policies need it
  CHECK(cpu.info.computeUnits > 0);
  CHECK(cpu.info.maxWorkGroupSize > 0);
  CHECK(cpu.info.localMemSize > 0);
  CHECK(cpu.info.key() == cpu.info.platformName + " / " + cpu.info.name);

  // a piece of its name, in other case, finds the same device
  DeviceSelector byName = DeviceSelector::cpu();
  std::string piece = cpu.info.name.substr(0, std::min<std::size_t>(6, cpu.info.name.size()));
  for (char& ch : piece) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  byName.nameContains = piece;
  CHECK(selectDevice(byName).info.name == cpu.info.name);

  byName.nameContains = "no-such-device-xyz";
  try {
    selectDevice(byName);
    FAIL("a name that matches nothing selected a device");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::NoDevice);
    CHECK_THAT(e.what(), Catch::Contains("no-such-device-xyz") && Catch::Contains(cpu.info.name));
  }
}

TEST_CASE("MBKIN_OPENCL_DEVICE names the device unless the selector names one itself", "[opencl]") {
  const std::string name = selectDevice(DeviceSelector::cpu()).info.name;
  {
    ScopedEnv env(kDeviceEnvironmentVariable, name.substr(name.size() / 2).c_str());
    CHECK(selectDevice(DeviceSelector::cpu()).info.name == name);
  }
  {
    ScopedEnv env(kDeviceEnvironmentVariable, "bogus-device-from-env");
    try {
      selectDevice(DeviceSelector::cpu());
      FAIL("the variable's name was ignored");
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::NoDevice);
      CHECK_THAT(e.what(), Catch::Contains("bogus-device-from-env") && Catch::Contains(kDeviceEnvironmentVariable));
    }
    DeviceSelector own = DeviceSelector::cpu();
    own.nameContains = name;  // the selector's own name wins
    CHECK(selectDevice(own).info.name == name);
    own.nameContains.clear();
    own.useEnvironment = false;  // or the selector ignores the variable
    CHECK(selectDevice(own).info.name == name);
    // the policies choose through the same selector
    CHECK_THROWS_AS(mbkin::OpenCLCpu(), Error);
  }
}

TEST_CASE("a missing device type is an error unless a fallback is asked for, and then it is reported", "[opencl]") {
  ScopedEnv env(kDeviceEnvironmentVariable, nullptr);
  // no platform we run on offers CL_DEVICE_TYPE_ACCELERATOR
  DeviceSelector acc = DeviceSelector::withType(DeviceType::Accelerator);
  try {
    selectDevice(acc);
    FAIL("an accelerator was found");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::NoDevice);
    CHECK_THAT(e.what(), Catch::Contains("no OpenCL accelerator device") && Catch::Contains("devices found"));
  }
  acc.fallback = Fallback::AnyType;
  const DeviceSelection s = selectDevice(acc);
  CHECK(s.fellBack);
  CHECK(s.info.type != DeviceType::Accelerator);
  CHECK_THAT(s.note, Catch::Contains("fell back") && Catch::Contains(s.info.name));

  // the policy reports it too
  mbkin::opencl::PolicyOptions o;
  o.device = acc;
  const mbkin::OpenCLPolicy p(o);
  CHECK(p.fellBack());
  CHECK_THAT(p.selection().note, Catch::Contains("fell back"));
  CHECK_FALSE(mbkin::OpenCLCpu().fellBack());
}

TEST_CASE("a device without double precision is refused with its name", "[opencl]") {
  DeviceInfo info = selectDevice(DeviceSelector::cpu()).info;
  CHECK_NOTHROW(requirePrecision(info, Precision::Double));
  info.fp64 = false;
  CHECK_NOTHROW(requirePrecision(info, Precision::Single));
  try {
    requirePrecision(info, Precision::Double);
    FAIL("double precision was accepted without cl_khr_fp64");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::NoDoublePrecision);
    CHECK_THAT(e.what(), Catch::Contains(info.name) && Catch::Contains("cl_khr_fp64"));
  }
}

TEST_CASE("one runtime per device is shared, and a program is built once", "[opencl]") {
  auto a = Runtime::shared(DeviceSelector::cpu());
  auto b = Runtime::shared(DeviceSelector::cpu());
  CHECK(a.get() == b.get());
  const std::string src = "__kernel void twice(__global float* x) { x[get_global_id(0)] *= 2.0f; }";
  const std::size_t before = a->programsBuilt();
  cl::Program p1 = a->program("twice", src, "-DFIRST=1");
  CHECK(a->programsBuilt() == before + 1);
  cl::Program p2 = b->program("twice", src, "-DFIRST=1");
  CHECK(a->programsBuilt() == before + 1);  // from the cache
  CHECK(p1() == p2());
  a->program("twice", src, "-DFIRST=2");  // other options: another program
  CHECK(a->programsBuilt() == before + 2);

  // and it runs
  cl::Kernel k = a->kernel("twice", src, "-DFIRST=1");
  cl::Buffer buf = a->allocate(4 * sizeof(float));
  const float in[4] = {1, 2, 3, 4};
  REQUIRE(a->queue().enqueueWriteBuffer(buf, CL_TRUE, 0, sizeof in, in) == CL_SUCCESS);
  REQUIRE(k.setArg(0, buf) == CL_SUCCESS);
  REQUIRE(a->queue().enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(4)) == CL_SUCCESS);
  float out[4] = {};
  REQUIRE(a->queue().enqueueReadBuffer(buf, CL_TRUE, 0, sizeof out, out) == CL_SUCCESS);
  CHECK(out[3] == 8.0f);
}

TEST_CASE("a kernel that does not compile is an error that carries the build log", "[opencl]") {
  auto rt = Runtime::shared(DeviceSelector::cpu());
  const std::string bad = "__kernel void broken(__global float* x) { x[0] = undeclared_name_q7 + 1.0f; }";
  try {
    rt->program("broken", bad, "");
    FAIL("a broken kernel built");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::BuildFailed);
    CHECK(e.code() == CL_BUILD_PROGRAM_FAILURE);
    CHECK_THAT(e.buildLog(), Catch::Contains("undeclared_name_q7"));
    CHECK_THAT(e.what(), Catch::Contains("broken") && Catch::Contains("build log") && Catch::Contains("undeclared_name_q7"));
  }
}

TEST_CASE("a buffer larger than the device can hold is an out-of-memory error with the sizes", "[opencl]") {
  auto rt = Runtime::shared(DeviceSelector::cpu());
  const std::size_t tooBig = static_cast<std::size_t>(rt->info().maxAllocSize) + 1;
  try {
    rt->allocate(tooBig);
    FAIL("an impossible buffer was allocated");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::OutOfMemory);
    CHECK_THAT(e.what(), Catch::Contains("CL_DEVICE_MAX_MEM_ALLOC_SIZE") && Catch::Contains("MiB"));
  }
  // the policy's buffers are sized before anything else: n = 2^17 needs 128 GiB per matrix
  mbkin::OpenCLCpu p;
  try {
    p.resize(1 << 17);
    FAIL("a policy for an impossible size was set up");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::OutOfMemory);
  }
  p.resize(4);  // and it stays usable
  Eigen::VectorXd y;
  p.multiply(Eigen::MatrixXd::Identity(4, 4), Eigen::VectorXd::Ones(4), y);
  CHECK(y == Eigen::VectorXd::Ones(4));
}

TEST_CASE("device errors are mbkin::Errors: one handler catches them with the rest of mbkin's", "[opencl]") {
  static_assert(std::is_base_of_v<mbkin::Error, Error>);
  DeviceSelector byName = DeviceSelector::cpu();
  byName.nameContains = "no-such-device-xyz";
  try {
    selectDevice(byName);
    FAIL("a name that matches nothing selected a device");
  } catch (const mbkin::Error& e) {
    CHECK_THAT(e.what(), Catch::StartsWith("mbkin::opencl: "));
    const auto* device = dynamic_cast<const Error*>(&e);
    REQUIRE(device != nullptr);
    CHECK((device->kind() == ErrorKind::NoDevice || device->kind() == ErrorKind::NoPlatform));
  }
}

TEST_CASE("error kinds and OpenCL codes have names", "[opencl]") {
  CHECK(std::string(toString(ErrorKind::NoPlatform)) == "no platform");
  CHECK(std::string(toString(ErrorKind::OutOfMemory)) == "out of memory");
  CHECK(std::string(errorName(CL_OUT_OF_RESOURCES)) == "CL_OUT_OF_RESOURCES");
  CHECK(std::string(errorName(-1001)) == "CL_PLATFORM_NOT_FOUND_KHR");
  const Error e(ErrorKind::Runtime, "something", CL_INVALID_VALUE);
  CHECK_THAT(e.what(), Catch::StartsWith("mbkin::opencl: something") && Catch::Contains("CL_INVALID_VALUE"));
  CHECK(std::string(toString(DeviceType::Gpu)) == "GPU");
}
