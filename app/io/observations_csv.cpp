#include "app/io/observations_csv.hpp"

#include <charconv>
#include <cmath>

#include "registration/error.hpp"

namespace sram::app {
namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

double number(const std::string& field, const std::string& column, const std::string& name, int line) {
  double v = 0.0;
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, v);
  if (field.empty() || ec != std::errc() || ptr != end)
    throw InputError(located(name, line, column + " '" + field + "' is not a number"));
  if (!std::isfinite(v)) throw InputError(located(name, line, column + " is not finite"));
  return v;
}

}  // namespace

std::vector<Observation> read_observations_csv(const std::string& text, const std::string& name) {
  const std::vector<std::string> plain = {"x_mm", "y_mm", "nx", "ny", "force_N"};
  std::vector<std::string> columns;
  std::vector<Observation> obs;
  int line_no = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    const std::string line = trim(text.substr(pos, eol - pos));
    pos = eol + 1;
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = split(line);
    if (columns.empty()) {
      std::vector<std::string> timed = plain;
      timed.insert(timed.begin(), "t_s");
      if (f != plain && f != timed)
        throw InputError(located(name, line_no, "header must be 'x_mm,y_mm,nx,ny,force_N' (optionally led by "
                                                "'t_s'), found '" + line + "'"));
      columns = f;
      continue;
    }
    if (f.size() != columns.size())
      throw InputError(located(name, line_no, std::string(f.size() < columns.size() ? "too few" : "too many") +
                                                  " columns: " + std::to_string(f.size()) + " instead of " +
                                                  std::to_string(columns.size())));
    const size_t o = columns.size() - plain.size();
    if (o) number(f[0], columns[0], name, line_no);  // t_s: checked, not used
    Observation ob;
    ob.p_t = Vec2(number(f[o], columns[o], name, line_no), number(f[o + 1], columns[o + 1], name, line_no));
    const Vec2 n(number(f[o + 2], columns[o + 2], name, line_no), number(f[o + 3], columns[o + 3], name, line_no));
    ob.force_N = number(f[o + 4], columns[o + 4], name, line_no);
    if (std::abs(n.norm() - 1.0) > 1e-3)
      throw InputError(located(name, line_no, "normal (nx, ny) has length " + std::to_string(n.norm()) +
                                                  ", must be a unit vector"));
    if (ob.force_N < 0.0)
      throw InputError(located(name, line_no, "force_N is negative (" + f[o + 4] + ")"));
    ob.u_n = n / n.norm();
    obs.push_back(ob);
  }
  if (columns.empty()) throw InputError(located(name, 0, "empty file (no header x_mm,y_mm,nx,ny,force_N)"));
  if (obs.empty()) throw InputError(located(name, line_no, "no observations after the header"));
  return obs;
}

}  // namespace sram::app
