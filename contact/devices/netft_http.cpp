// cpp-httplib stays in this file and the simulated peer's: it is a large header. It pulls in
// <resolv.h>, whose `_res` macro breaks Eigen's headers: Eigen is included first.
#include "contact/devices/netft_driver.hpp"

#include <httplib.h>

namespace sram {

bool fetch_netftapi2(const std::string& host, int port, int timeout_ms, std::string& body, std::string& error) {
  std::string url = "http://" + host + ":" + std::to_string(port) + "/netftapi2.xml";
  httplib::Client client(host, port);
  client.set_connection_timeout(std::chrono::milliseconds(timeout_ms));
  client.set_read_timeout(std::chrono::milliseconds(timeout_ms));
  client.set_write_timeout(std::chrono::milliseconds(timeout_ms));
  auto res = client.Get("/netftapi2.xml");
  if (!res) {
    error = url + ": " + httplib::to_string(res.error());
    return false;
  }
  if (res->status != 200) {
    error = url + ": HTTP status " + std::to_string(res->status);
    return false;
  }
  body = res->body;
  return true;
}

}  // namespace sram
