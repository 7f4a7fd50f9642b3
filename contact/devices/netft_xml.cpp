#include "contact/devices/netft_xml.hpp"

#include <libxml/parser.h>
#include <libxml/tree.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>

namespace sram {
namespace {

std::string trim(const std::string& s) {
  size_t a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

}  // namespace

bool parse_netftapi2(const std::string& xml, NetFtCalibration& out, std::string& error) {
  // XML_PARSE_NONET: never fetch external entities; NOENT off: entities are not expanded.
  std::unique_ptr<xmlDoc, void (*)(xmlDoc*)> doc(
      xmlReadMemory(xml.data(), static_cast<int>(xml.size()), "netftapi2.xml", nullptr,
                    XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING),
      xmlFreeDoc);
  if (!doc) {
    error = "netftapi2.xml is not an XML document";
    return false;
  }
  xmlNode* root = xmlDocGetRootElement(doc.get());
  if (!root || std::string(reinterpret_cast<const char*>(root->name)) != "netft") {
    error = "netftapi2.xml: root element is not <netft>";
    return false;
  }
  std::map<std::string, std::string> values;
  for (xmlNode* n = root->children; n; n = n->next) {
    if (n->type != XML_ELEMENT_NODE) continue;
    xmlChar* text = xmlNodeGetContent(n);
    values[reinterpret_cast<const char*>(n->name)] = text ? trim(reinterpret_cast<const char*>(text)) : "";
    xmlFree(text);
  }
  auto number = [&](const char* key, double& v) {
    auto it = values.find(key);
    if (it == values.end()) {
      error = std::string("netftapi2.xml: element <") + key + "> is missing";
      return false;
    }
    char* end = nullptr;
    v = std::strtod(it->second.c_str(), &end);
    if (it->second.empty() || *end != '\0' || !std::isfinite(v) || v <= 0) {
      error = std::string("netftapi2.xml: <") + key + "> '" + it->second + "' is not a positive number";
      return false;
    }
    return true;
  };
  if (!number("cfgcpf", out.counts_per_force) || !number("cfgcpt", out.counts_per_torque)) return false;
  out.force_unit = values.count("scfgfu") ? values["scfgfu"] : "N";
  out.torque_unit = values.count("scfgtu") ? values["scfgtu"] : "Nm";
  if (out.force_unit != "N") {
    error = "netftapi2.xml: force unit <scfgfu> is '" + out.force_unit + "', expected N";
    return false;
  }
  if (out.torque_unit != "Nm" && out.torque_unit != "N-m") {
    error = "netftapi2.xml: torque unit <scfgtu> is '" + out.torque_unit + "', expected Nm";
    return false;
  }
  return true;
}

std::string make_netftapi2(double counts_per_force, double counts_per_torque) {
  auto num = [](double v) { return std::to_string(static_cast<long long>(std::llround(v))); };
  return "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n<netft>\n"
         "<setserial>FT-SIM-0001</setserial>\n<setfwver>sram-sim</setfwver>\n"
         "<cfgcpf>" + num(counts_per_force) + "</cfgcpf>\n<cfgcpt>" + num(counts_per_torque) +
         "</cfgcpt>\n<scfgfu>N</scfgfu>\n<scfgtu>Nm</scfgtu>\n<comrdtrate>1000</comrdtrate>\n</netft>\n";
}

}  // namespace sram
