// JOB.yaml (app/cell/job_runner load_job: the scenario reader app/io/scenario with the job's
// keys, part.dxf required) with --set overrides: the bytes before the first NUL are the file, each
// line after it one "dotted.key=value" override. Only sram::InputError may come out.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "app/io/scenario.hpp"
#include "registration/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t nul = input.find('\0');
  std::vector<std::string> overrides;
  if (nul != std::string::npos) {
    std::istringstream rest(input.substr(nul + 1));
    for (std::string line; std::getline(rest, line);) overrides.push_back(line);
  }
  try {
    // A path under /fuzz/jobs/: relative part and camera paths resolve there (never read here).
    const sram::app::Scenario job = sram::app::parse_scenario(input.substr(0, nul), "/fuzz/jobs/job.yaml", overrides);
    (void)job;
  } catch (const sram::InputError&) {
  }
  return 0;
}
