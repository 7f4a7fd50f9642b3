#include "app/io/dataset_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "app/io/camera_yaml.hpp"
#include "app/io/part_loader.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

// "x [mm]" -> name "x", unit "mm"; "qw" -> "qw", "" ; has_unit tells "[]" from no brackets.
void split_header_field(const std::string& field, std::string* name, std::string* unit) {
  const std::string f = trim(field);
  const size_t open = f.find('[');
  const size_t close = f.rfind(']');
  if (open == std::string::npos || close == std::string::npos || close < open) {
    *name = f;
    *unit = "";
    return;
  }
  *name = trim(f.substr(0, open));
  *unit = trim(f.substr(open + 1, close - open - 1));
}

// Units compared without blanks and with the usual spellings of a product: "N m" = "Nm" = "N*m".
std::string canonical_unit(std::string u) {
  std::string out;
  for (char c : u)
    if (!std::isspace(static_cast<unsigned char>(c)) && c != '*' && c != '.' && c != '\xb7') out += c;
  if (out == "1" || out == "-") out = "";
  return out;
}

bool is_header(const std::string& content) {
  const std::string first = lower(trim(split_commas(content).front()));
  return first.rfind("timestamp", 0) == 0;
}

void check_header(const std::string& content, const std::string& file, int line, const std::vector<ColumnSpec>& cols) {
  const std::vector<std::string> fields = split_commas(content);
  std::vector<ColumnSpec> expected{{"timestamp", "ns"}};
  expected.insert(expected.end(), cols.begin(), cols.end());
  auto spell = [](const ColumnSpec& c) { return c.unit.empty() ? c.name : c.name + " [" + c.unit + "]"; };
  if (fields.size() < expected.size()) {
    std::string want;
    for (const auto& c : expected) want += (want.empty() ? "" : ",") + spell(c);
    throw InputError(located(file, line, "header has " + std::to_string(fields.size()) + " columns, expected at least " +
                                             std::to_string(expected.size()) + ": " + want));
  }
  for (size_t i = 0; i < expected.size(); ++i) {
    std::string name, unit;
    split_header_field(fields[i], &name, &unit);
    const std::string col = "column " + std::to_string(i + 1) + " '" + trim(fields[i]) + "'";
    if (lower(name) != lower(expected[i].name))
      throw InputError(located(file, line, col + ": expected '" + spell(expected[i]) + "'"));
    if (canonical_unit(unit) != canonical_unit(expected[i].unit)) {
      const std::string want = expected[i].unit.empty() ? "no unit (dimensionless)" : "[" + expected[i].unit + "]";
      throw InputError(located(file, line, col + ": wrong unit '" + unit + "', expected " + want));
    }
  }
}

// Whole-field numbers: strtod / strtoll must consume all but surrounding blanks.
bool blank_rest(const char* p) {
  while (*p) {
    if (!std::isspace(static_cast<unsigned char>(*p))) return false;
    ++p;
  }
  return true;
}

}  // namespace

StreamTable parse_stream_csv(const std::string& text, const std::string& file, const std::vector<ColumnSpec>& columns,
                             bool text_column) {
  StreamTable table;
  table.file = file;
  const size_t n_numeric = columns.size() - (text_column ? 1 : 0);
  table.values.assign(n_numeric, {});
  const size_t n_fields = 1 + columns.size();

  bool have_header = false;
  int header_line = 0;
  int line_no = 0;
  size_t pos = 0;
  std::string line;
  std::vector<char*> fields;
  while (pos < text.size()) {
    size_t eol = text.find('\n', pos);
    const bool last_without_newline = eol == std::string::npos;
    if (last_without_newline) eol = text.size();
    line.assign(text, pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (blank_rest(line.c_str())) continue;

    if (line[0] == '#') {
      if (!have_header && is_header(line.substr(1))) {
        check_header(line.substr(1), file, line_no, columns);
        have_header = true;
        header_line = line_no;
      }
      continue;
    }
    if (!have_header) {
      if (is_header(line)) {
        check_header(line, file, line_no, columns);
        have_header = true;
        header_line = line_no;
        continue;
      }
      throw InputError(located(file, line_no, "data before the header line (expected '#timestamp [ns],...')"));
    }

    // Split in place (commas become NULs): no allocation per row.
    fields.clear();
    fields.push_back(&line[0]);
    for (char& ch : line)
      if (ch == ',') {
        ch = '\0';
        fields.push_back(&ch + 1);
      }
    if (fields.size() < n_fields)
      throw InputError(located(file, line_no, "too few columns: " + std::to_string(fields.size()) + ", expected " +
                                                  std::to_string(n_fields) +
                                                  (last_without_newline ? " (file truncated?)" : "")));
    errno = 0;
    char* end = nullptr;
    const long long t = std::strtoll(fields[0], &end, 10);
    if (end == fields[0] || !blank_rest(end) || errno == ERANGE)
      throw InputError(located(file, line_no, "time stamp '" + trim(fields[0]) + "' is not an integer number of ns"));
    if (!table.t_ns.empty() && t <= table.t_ns.back()) {
      const std::string ts = std::to_string(t);
      const std::string prev = std::to_string(table.t_ns.back()) + " on line " + std::to_string(table.line.back());
      throw InputError(located(file, line_no,
                               (t == table.t_ns.back() ? "duplicate time stamp " + ts + " (also "
                                                       : "time stamp " + ts + " is not after the previous one (") +
                                   prev + ")"));
    }
    table.t_ns.push_back(t);
    table.line.push_back(line_no);
    size_t c = 0;
    for (size_t i = 1; i < n_fields; ++i) {
      if (text_column && i == 1) {
        const std::string v = trim(fields[i]);
        if (v.empty()) throw InputError(located(file, line_no, "column 2 (" + columns[0].name + ") is empty"));
        table.text.push_back(v);
        continue;
      }
      const char* f = fields[i];
      char* e = nullptr;
      const double v = std::strtod(f, &e);
      if (e == f || !blank_rest(e))
        throw InputError(located(file, line_no, "column " + std::to_string(i + 1) + " (" + columns[i - 1].name +
                                                    ") '" + trim(f) + "' is not a number"));
      if (!std::isfinite(v))
        throw InputError(located(file, line_no, "column " + std::to_string(i + 1) + " (" + columns[i - 1].name +
                                                    ") is " + trim(f) + ", not a finite number"));
      table.values[c++].push_back(v);
    }
  }
  if (!have_header) throw InputError(located(file, line_no, "no header line ('#timestamp [ns],...')"));
  if (table.t_ns.empty()) throw InputError(located(file, header_line, "empty stream: no data rows after the header"));
  return table;
}

const std::vector<ColumnSpec>& ft_columns() {
  static const std::vector<ColumnSpec> c{{"fx", "N"},   {"fy", "N"},   {"fz", "N"},
                                         {"tx", "N m"}, {"ty", "N m"}, {"tz", "N m"}};
  return c;
}
const std::vector<ColumnSpec>& robot_columns() {
  static const std::vector<ColumnSpec> c{{"x", "mm"}, {"y", "mm"}, {"z", "mm"}, {"qw", ""},
                                         {"qx", ""},  {"qy", ""},  {"qz", ""}};
  return c;
}
const std::vector<ColumnSpec>& path_columns() {
  static const std::vector<ColumnSpec> c{{"x", "mm"}, {"y", "mm"}, {"nx", ""}, {"ny", ""}};
  return c;
}
const std::vector<ColumnSpec>& groundtruth_columns() {
  static const std::vector<ColumnSpec> c{{"dx", "mm"}, {"dy", "mm"}, {"theta", "deg"}, {"dr", "mm"}};
  return c;
}

Dataset read_dataset(const std::string& dir_in) {
  Dataset d;
  const fs::path dir = fs::path(dir_in);
  if (!fs::is_directory(dir)) throw InputError(located(dir_in, 0, "not a dataset folder (no such directory)"));
  d.dir = dir.string();
  d.name = fs::absolute(dir).lexically_normal().filename().string();
  if (d.name.empty()) d.name = fs::absolute(dir).lexically_normal().parent_path().filename().string();

  const std::string yaml = (dir / "dataset.yaml").string();
  d.scenario = load_scenario(yaml);
  if (d.scenario.part_dxf.empty()) throw InputError(located(yaml, 0, "key 'part.dxf' is missing"));
  d.part = load_part(d.scenario.part_dxf, d.scenario.part_index);

  d.camera = read_camera_yaml((dir / "cam0" / "sensor.yaml").string());

  const std::string cam_csv = (dir / "cam0" / "data.csv").string();
  const StreamTable cam = parse_stream_csv(read_text_file(cam_csv), cam_csv, {{"filename", ""}}, true);
  for (size_t i = 0; i < cam.t_ns.size(); ++i) {
    const fs::path image = dir / "cam0" / "data" / cam.text[i];
    if (!fs::is_regular_file(image))
      throw InputError(located(cam_csv, cam.line[i], "image '" + cam.text[i] + "' is missing (no file " +
                                                         image.string() + ")"));
    d.image_t_ns.push_back(cam.t_ns[i]);
    d.image_files.push_back(image.string());
  }
  d.first_image = cv::imread(d.image_files.front(), cv::IMREAD_GRAYSCALE);
  if (d.first_image.empty())
    throw InputError(located(cam_csv, cam.line.front(), "image '" + cam.text.front() + "' cannot be decoded"));
  if (d.first_image.cols != d.camera.width || d.first_image.rows != d.camera.height)
    throw InputError(located(cam_csv, cam.line.front(),
                             "image '" + cam.text.front() + "' is " + std::to_string(d.first_image.cols) + "x" +
                                 std::to_string(d.first_image.rows) + " px, cam0/sensor.yaml says " +
                                 std::to_string(d.camera.width) + "x" + std::to_string(d.camera.height)));

  auto stream = [&](const char* sub, const std::vector<ColumnSpec>& cols) {
    const std::string file = (dir / sub / "data.csv").string();
    return parse_stream_csv(read_text_file(file), file, cols);
  };
  d.ft = stream("ft0", ft_columns());
  d.robot = stream("robot0", robot_columns());
  d.path = stream("path", path_columns());
  for (size_t i = 0; i < d.path.t_ns.size(); ++i) {
    double& nx = d.path.values[2][i];
    double& ny = d.path.values[3][i];
    const double norm = std::hypot(nx, ny);
    if (std::abs(norm - 1.0) > 1e-3)
      throw InputError(located(d.path.file, d.path.line[i],
                               "path normal (nx, ny) has length " + std::to_string(norm) + ", expected a unit vector"));
    nx /= norm;
    ny /= norm;
  }
  if (fs::exists(dir / "groundtruth" / "data.csv")) d.groundtruth = stream("groundtruth", groundtruth_columns());
  return d;
}

}  // namespace sram::app
