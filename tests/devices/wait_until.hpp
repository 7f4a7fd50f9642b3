// Bounded polling for the network tests: every wait ends by itself.
#pragma once

#include <chrono>
#include <functional>
#include <thread>

namespace sram::test {

inline bool wait_until(const std::function<bool()>& done, int timeout_ms = 3000) {
  auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

}  // namespace sram::test
