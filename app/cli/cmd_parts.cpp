// sram parts FILE.dxf [--tolerance MM] [--json]: what the drawing holds, one row per part.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "app/cli/commands.hpp"
#include "app/cli/validators.hpp"
#include "app/io/part_loader.hpp"
#include "app/report/parts_report.hpp"

namespace sram::app {

void add_parts_command(CLI::App& app) {
  struct Args {
    std::string dxf;
    double tolerance_mm = kDefaultToleranceMm;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("parts", "List the parts (closed outlines with their holes) of a DXF drawing");
  cmd->add_option("file", args->dxf, "DXF drawing")->required();
  cmd->add_option("--tolerance", args->tolerance_mm, "Endpoint gap joined when chaining, mm")
      ->check(positive(100.0));
  cmd->add_flag("--json", args->json, "Print JSON instead of a table");
  cmd->callback([args] {
    const LoadedDrawing d = load_drawing(args->dxf, args->tolerance_mm);
    const auto& parts = d.found.parts;
    nlohmann::json j = drawing_json(d);
    j["file"] = args->dxf;
    if (args->json) {
      std::printf("%s\n", j.dump(2).c_str());
      return;
    }
    std::printf("%s: %zu part(s), units %s\n", args->dxf.c_str(), parts.size(),
                d.drawing.mm_per_unit == 1.0 ? "mm" : (std::to_string(d.drawing.mm_per_unit) + " mm/unit").c_str());
    std::printf("%5s %10s %5s %23s %23s %13s %15s\n", "index", "primitives", "holes", "bbox min (mm)",
                "bbox max (mm)", "perimeter mm", "area mm2");
    for (const auto& pj : j["parts"]) {
      std::printf("%5d %10d %5d %11.4f %11.4f %11.4f %11.4f %13.6f %15.6f%s\n", pj["index"].get<int>(),
                  pj["primitives"].get<int>(), pj["holes"].get<int>(), pj["bbox_min_mm"][0].get<double>(),
                  pj["bbox_min_mm"][1].get<double>(), pj["bbox_max_mm"][0].get<double>(),
                  pj["bbox_max_mm"][1].get<double>(), pj["perimeter_mm"].get<double>(),
                  pj["area_mm2"].get<double>(), pj["closed"].get<bool>() ? "" : "  NOT CLOSED (see warnings)");
    }
    for (const auto& w : j["warnings"]) std::fprintf(stderr, "warning: %s\n", w.get<std::string>().c_str());
    for (size_t i = 0; i < parts.size(); ++i)
      for (const auto& pr : d.found.problems[i]) std::fprintf(stderr, "warning: part %zu: %s\n", i, pr.c_str());
  });
}

}  // namespace sram::app
