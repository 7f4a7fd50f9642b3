// Every input the fuzzers found (tests/fuzz/regressions/<target>/, one file per finding, named
// after what it broke) fed to the reader it broke: each must end in one clear sram::InputError,
// not a crash, a sanitizer report, a hang or another exception (a former hang, slow_*, may also
// be accepted: it must finish). The ASan/UBSan build
// (tests/sanitize.sh) is what proves "no undefined behaviour" for them.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>

#include "app/cell/cell_config.hpp"
#include "app/io/camera_yaml.hpp"
#include "app/io/dataset_reader.hpp"
#include "app/io/observations_csv.hpp"
#include "app/io/scenario.hpp"
#include "registration/dxf.hpp"
#include "registration/error.hpp"
#include "registration/loops.hpp"

namespace {

namespace fs = std::filesystem;
using namespace sram::app;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The same calls as tests/fuzz/fuzz_<target>.cpp.
const std::map<std::string, std::function<void(const std::string&)>>& readers() {
  static const std::map<std::string, std::function<void(const std::string&)>> r{
      {"dxf", [](const std::string& t) { sram::find_parts(sram::parse_dxf(t, "fuzz.dxf").primitives, 0.01); }},
      {"camera_yaml", [](const std::string& t) { parse_camera_yaml(t, "fuzz/CAMERA.yaml"); }},
      {"cell_yaml", [](const std::string& t) { parse_cell_config(t, "/fuzz/cells/cell.yaml"); }},
      {"observations_csv", [](const std::string& t) { read_observations_csv(t, "fuzz.csv"); }},
      {"scenario",
       [](const std::string& t) {
         const size_t nul = t.find('\0');
         std::vector<std::string> overrides;
         if (nul != std::string::npos) {
           std::istringstream rest(t.substr(nul + 1));
           for (std::string line; std::getline(rest, line);) overrides.push_back(line);
         }
         parse_scenario(t.substr(0, nul), "/fuzz/scenario.yaml", overrides);
       }},
      {"dataset",
       [](const std::string& t) {
         if (t.empty()) throw sram::InputError("empty");
         const int which = static_cast<unsigned char>(t[0]) % 6;
         const std::string text = t.substr(1);
         if (which == 5) {
           parse_scenario(text, "/fuzz/dataset/dataset.yaml");
           return;
         }
         static const std::vector<ColumnSpec> cam{{"filename", ""}};
         const std::vector<ColumnSpec>* cols[] = {&cam, &ft_columns(), &robot_columns(), &path_columns(),
                                                  &groundtruth_columns()};
         parse_stream_csv(text, "fuzz/data.csv", *cols[which], which == 0);
       }},
  };
  return r;
}

TEST(FuzzRegressions, EveryFoundInputIsAClearInputError) {
  const fs::path dir = fs::path(SRAM_SOURCE_DIR) / "tests" / "fuzz" / "regressions";
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  int inputs = 0;
  for (const auto& target : fs::directory_iterator(dir)) {
    const std::string name = target.path().filename().string();
    if (name == "web") continue;  // HTTP requests: replayed by test_web (WebFuzzRegressions)
    ASSERT_TRUE(readers().count(name)) << "no reader for regressions/" << name;
    for (const auto& file : fs::directory_iterator(target.path())) {
      SCOPED_TRACE(file.path().string());
      const std::string text = slurp(file.path());
      // A hang found by the fuzzer (slow_*) may be a valid input: it must only finish.
      const bool hang = file.path().filename().string().rfind("slow_", 0) == 0;
      try {
        readers().at(name)(text);
        if (!hang) ADD_FAILURE() << "accepted without an error";
      } catch (const sram::InputError& e) {
        EXPECT_GT(std::string(e.what()).size(), 10u);
      } catch (const std::exception& e) {
        ADD_FAILURE() << "not an InputError: " << e.what();
      }
      ++inputs;
    }
  }
  EXPECT_GE(inputs, 7);
}

// The values behind the first findings, as a user would write them: refused with the key or DXF
// line named (they used to be cast to int: undefined behaviour).
TEST(FuzzRegressions, OutOfRangeIntegersAreNamed) {
  const std::string cam = slurp(fs::path(SRAM_SOURCE_DIR) / "data/cameras/overhead.yaml");
  try {
    parse_camera_yaml(cam.substr(0, cam.find("image_width")) + "image_width: 1e10\n" +
                          cam.substr(cam.find('\n', cam.find("image_width")) + 1),
                      "cam.yaml");
    ADD_FAILURE();
  } catch (const sram::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("image_width"), std::string::npos) << e.what();
  }
  const std::string dxf = "  0\nSECTION\n  2\nHEADER\n  9\n$INSUNITS\n 70\n4142135623730951\n  0\nENDSEC\n  0\nEOF\n";
  try {
    sram::parse_dxf(dxf, "d.dxf");
    ADD_FAILURE();
  } catch (const sram::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("d.dxf:8:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("$INSUNITS"), std::string::npos) << e.what();
  }
}

}  // namespace
