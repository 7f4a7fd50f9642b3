// One error type for bad input anywhere: the message is the whole user-facing line
// ("file:line: what is wrong"), so the program prints it as it is and exits non-zero.
#pragma once

#include <stdexcept>
#include <string>

namespace sram {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// "where: what" or "where:line: what" when line > 0.
inline std::string located(const std::string& where, int line, const std::string& what) {
  return line > 0 ? where + ":" + std::to_string(line) + ": " + what : where + ": " + what;
}

}  // namespace sram
