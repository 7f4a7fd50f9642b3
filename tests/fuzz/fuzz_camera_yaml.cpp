// CAMERA.yaml (app/io/camera_yaml): ROS camera_info layout plus table extrinsics. Only
// sram::InputError may come out.
#include <cstddef>
#include <cstdint>
#include <string>

#include "app/io/camera_yaml.hpp"
#include "registration/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    sram::app::parse_camera_yaml(text, "fuzz/CAMERA.yaml");
  } catch (const sram::InputError&) {
  }
  return 0;
}
