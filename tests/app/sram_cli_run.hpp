// Running the `sram` program from a test: its exit code, stdout and stderr (the command-line
// tests of test_app; SRAM_BINARY is the built program, set by CMakeLists.txt).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace sram_test {

struct CliRun {
  int status = -1;  // exit code; -1 if it did not exit (a signal)
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Runs `sram ARGS` (a shell-quoted argument string) with dir as its working directory; stdout and
/// stderr go through dir/stdout.txt and dir/stderr.txt.
inline CliRun run_sram(const std::string& args, const std::filesystem::path& dir) {
  const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = "cd '" + dir.string() + "' && '" + std::string(SRAM_BINARY) + "' " + args + " > '" +
                          out.string() + "' 2> '" + err.string() + "'";
  const int raw = std::system(cmd.c_str());
  CliRun r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace sram_test
