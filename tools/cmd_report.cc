// `psfm report --output DIR`: (re)writes DIR/report.html from a finished `psfm reconstruct`
// output folder (report.json, match_graph.json, wcds.json, clusters.json, sparse/).
#include <filesystem>
#include <memory>
#include <string>

#include "tools/command.h"
#include "tools/output_guard.h"
#include "tools/report_html.h"

namespace psfm::cli {
namespace {

struct ReportCommandOptions {
  std::string output_dir;
  std::string title = "psfm reconstruction report";
};

RegisterCommand reg({"report", "Write report.html (summary, stage times, match graph, WCDS, clusters, errors)",
                     [](CLI::App& app) -> Runner {
                       auto o = std::make_shared<ReportCommandOptions>();
                       app.add_option("--output", o->output_dir,
                                      "Output folder of `psfm reconstruct`; report.html is written into it")
                           ->required();
                       app.add_option("--title", o->title, "Title shown at the top of the report");
                       return [o]() {
                         RequireInputFolder("--output", o->output_dir);
                         const std::string html = (std::filesystem::path(o->output_dir) / "report.html").string();
                         CheckOutputFile("--output", html, "report", report::IsReportHtml, {});
                         report::ReportInputs in = report::LoadReportInputs(o->output_dir);
                         in.title = o->title;
                         const std::string path = report::WriteReportHtml(o->output_dir, in);
                         Info("report: wrote " + path + " (" + std::to_string(NumRegisteredImages(in.model)) +
                              " registered images, " + std::to_string(in.model.points3D.size()) + " points)");
                         return 0;
                       };
                     }});

}  // namespace
}  // namespace psfm::cli
