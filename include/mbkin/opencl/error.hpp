#pragma once
/// \file
/// \brief The one exception type of mbkin's OpenCL layer, and the names of OpenCL error codes.

#include <string>
#include <utility>

#include "../core/error.hpp"
#include "clhpp.hpp"

namespace mbkin::opencl {

/// \brief What went wrong, for callers that react to the cause rather than the text.
enum class ErrorKind {
  NoPlatform,         ///< no OpenCL platform (no ICD installed or registered)
  NoDevice,           ///< no device of the requested type (and name)
  NoDoublePrecision,  ///< the device lacks cl_khr_fp64 and the computation is in double precision
  BuildFailed,        ///< a kernel program did not compile; Error::buildLog() holds the compiler's log
  OutOfMemory,        ///< a device buffer could not be allocated (too large, or the device is full)
  LaunchFailed,       ///< a kernel could not be enqueued (resources, work-group size)
  InvalidArgument,    ///< sizes that do not fit together, a bad parameter set, a malformed tuning file
  Runtime             ///< any other OpenCL failure
};

/// \brief The name of an error kind ("no platform", "no device", ...).
inline const char* toString(ErrorKind k) {
  switch (k) {
    case ErrorKind::NoPlatform: return "no platform";
    case ErrorKind::NoDevice: return "no device";
    case ErrorKind::NoDoublePrecision: return "no double precision";
    case ErrorKind::BuildFailed: return "build failed";
    case ErrorKind::OutOfMemory: return "out of memory";
    case ErrorKind::LaunchFailed: return "launch failed";
    case ErrorKind::InvalidArgument: return "invalid argument";
    case ErrorKind::Runtime: return "runtime error";
  }
  return "unknown";
}

/// \brief The symbolic name of an OpenCL error code ("CL_OUT_OF_RESOURCES", ...).
inline const char* errorName(cl_int code) {
  switch (code) {
    case CL_SUCCESS: return "CL_SUCCESS";
    case CL_DEVICE_NOT_FOUND: return "CL_DEVICE_NOT_FOUND";
    case CL_DEVICE_NOT_AVAILABLE: return "CL_DEVICE_NOT_AVAILABLE";
    case CL_COMPILER_NOT_AVAILABLE: return "CL_COMPILER_NOT_AVAILABLE";
    case CL_MEM_OBJECT_ALLOCATION_FAILURE: return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
    case CL_OUT_OF_RESOURCES: return "CL_OUT_OF_RESOURCES";
    case CL_OUT_OF_HOST_MEMORY: return "CL_OUT_OF_HOST_MEMORY";
    case CL_PROFILING_INFO_NOT_AVAILABLE: return "CL_PROFILING_INFO_NOT_AVAILABLE";
    case CL_BUILD_PROGRAM_FAILURE: return "CL_BUILD_PROGRAM_FAILURE";
    case CL_INVALID_VALUE: return "CL_INVALID_VALUE";
    case CL_INVALID_DEVICE_TYPE: return "CL_INVALID_DEVICE_TYPE";
    case CL_INVALID_PLATFORM: return "CL_INVALID_PLATFORM";
    case CL_INVALID_DEVICE: return "CL_INVALID_DEVICE";
    case CL_INVALID_CONTEXT: return "CL_INVALID_CONTEXT";
    case CL_INVALID_COMMAND_QUEUE: return "CL_INVALID_COMMAND_QUEUE";
    case CL_INVALID_MEM_OBJECT: return "CL_INVALID_MEM_OBJECT";
    case CL_INVALID_BUILD_OPTIONS: return "CL_INVALID_BUILD_OPTIONS";
    case CL_INVALID_PROGRAM: return "CL_INVALID_PROGRAM";
    case CL_INVALID_PROGRAM_EXECUTABLE: return "CL_INVALID_PROGRAM_EXECUTABLE";
    case CL_INVALID_KERNEL_NAME: return "CL_INVALID_KERNEL_NAME";
    case CL_INVALID_KERNEL: return "CL_INVALID_KERNEL";
    case CL_INVALID_ARG_INDEX: return "CL_INVALID_ARG_INDEX";
    case CL_INVALID_ARG_VALUE: return "CL_INVALID_ARG_VALUE";
    case CL_INVALID_ARG_SIZE: return "CL_INVALID_ARG_SIZE";
    case CL_INVALID_KERNEL_ARGS: return "CL_INVALID_KERNEL_ARGS";
    case CL_INVALID_WORK_DIMENSION: return "CL_INVALID_WORK_DIMENSION";
    case CL_INVALID_WORK_GROUP_SIZE: return "CL_INVALID_WORK_GROUP_SIZE";
    case CL_INVALID_WORK_ITEM_SIZE: return "CL_INVALID_WORK_ITEM_SIZE";
    case CL_INVALID_GLOBAL_OFFSET: return "CL_INVALID_GLOBAL_OFFSET";
    case CL_INVALID_EVENT_WAIT_LIST: return "CL_INVALID_EVENT_WAIT_LIST";
    case CL_INVALID_EVENT: return "CL_INVALID_EVENT";
    case CL_INVALID_OPERATION: return "CL_INVALID_OPERATION";
    case CL_INVALID_BUFFER_SIZE: return "CL_INVALID_BUFFER_SIZE";
    case CL_INVALID_GLOBAL_WORK_SIZE: return "CL_INVALID_GLOBAL_WORK_SIZE";
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
    default: return "unknown OpenCL error";
  }
}

/// \brief Thrown by mbkin's OpenCL layer: the cause (kind()), the OpenCL code where there is one,
///        and a message that names the device and the operation. An mbkin::Error, so that
///        `catch (const mbkin::Error&)` sees device failures too.
class Error : public mbkin::Error {
 public:
  /// \brief An error of kind \p kind with message \p what and OpenCL code \p code (CL_SUCCESS if none).
  Error(ErrorKind kind, const std::string& what, cl_int code = CL_SUCCESS, std::string buildLog = {})
      : mbkin::Error("mbkin::opencl: " + what +
                     (code != CL_SUCCESS ? std::string(" (") + errorName(code) + ", " + std::to_string(code) + ")"
                                         : std::string())),
        kind_(kind),
        code_(code),
        buildLog_(std::move(buildLog)) {}

  /// \brief The cause.
  ErrorKind kind() const noexcept { return kind_; }
  /// \brief The OpenCL error code (CL_SUCCESS when the error is mbkin's own finding).
  cl_int code() const noexcept { return code_; }
  /// \brief The compiler's log for ErrorKind::BuildFailed (also part of what()); empty otherwise.
  const std::string& buildLog() const noexcept { return buildLog_; }

 private:
  ErrorKind kind_;
  cl_int code_;
  std::string buildLog_;
};

namespace detail {

// Allocation-type failures say "out of memory" whatever call reported them.
inline bool isMemoryCode(cl_int code) {
  return code == CL_MEM_OBJECT_ALLOCATION_FAILURE || code == CL_OUT_OF_HOST_MEMORY;
}

/// Throws Error(kind, what) for a failed \p code; memory codes always become ErrorKind::OutOfMemory.
inline void check(cl_int code, ErrorKind kind, const std::string& what) {
  if (code == CL_SUCCESS) return;
  throw Error(isMemoryCode(code) ? ErrorKind::OutOfMemory : kind, what, code);
}

}  // namespace detail
}  // namespace mbkin::opencl
