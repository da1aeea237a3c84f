#pragma once
// The command-line helpers the benchmark executables share (gemm_cpu, gemm_opencl, mbkin_opencl_tune).

#include <sstream>
#include <string>
#include <vector>

namespace mbkin_bench {

// "a,b,,c" -> {"a", "b", "c"}
inline std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

// "256,512" -> {256, 512}; std::stoi's exceptions for what is not a number
inline std::vector<int> ints(const std::string& s) {
  std::vector<int> out;
  for (const auto& x : split(s)) out.push_back(std::stoi(x));
  return out;
}

// The value of "--key=value" when arg is that option, else nullptr.
inline const char* optionValue(const char* arg, const char* key) {
  const std::string k = std::string("--") + key + "=";
  return std::string(arg).rfind(k, 0) == 0 ? arg + k.size() : nullptr;
}

}  // namespace mbkin_bench
