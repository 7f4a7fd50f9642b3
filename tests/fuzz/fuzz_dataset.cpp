// The dataset files (app/io/dataset_reader): the first byte picks the file, the rest is its text:
// 0 cam0/data.csv, 1 ft0/data.csv, 2 robot0/data.csv, 3 path/data.csv, 4 groundtruth/data.csv,
// 5 dataset.yaml (a scenario). Only sram::InputError may come out; a stream that parses has one
// time stamp, one line and one value per column for every row, time stamps strictly increasing.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "app/io/dataset_reader.hpp"
#include "registration/error.hpp"

using namespace sram::app;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const int which = data[0] % 6;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    if (which == 5) {
      parse_scenario(text, "/fuzz/dataset/dataset.yaml");
      return 0;
    }
    static const std::vector<ColumnSpec> cam{{"filename", ""}};
    const std::vector<ColumnSpec>* cols[] = {&cam, &ft_columns(), &robot_columns(), &path_columns(),
                                             &groundtruth_columns()};
    const StreamTable t = parse_stream_csv(text, "fuzz/data.csv", *cols[which], which == 0);
    const size_t rows = t.t_ns.size();
    if (rows == 0 || t.line.size() != rows) std::abort();
    for (size_t i = 1; i < rows; ++i)
      if (t.t_ns[i] <= t.t_ns[i - 1]) std::abort();
    if (which == 0 && t.text.size() != rows) std::abort();
    for (const auto& column : t.values) {
      if (column.size() != rows) std::abort();
      for (double v : column)
        if (!std::isfinite(v)) std::abort();
    }
  } catch (const sram::InputError&) {
  }
  return 0;
}
