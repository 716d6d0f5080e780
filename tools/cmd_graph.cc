// `psfm graph`: builds the weighted match graph of a matched database (parallel/match_graph.h,
// paper Eq. 2-4), extracts the WCDS global-model images (parallel/wcds.h, Eq. 5-6) and the
// normalized-cut clusters (parallel/normalized_cut.h), and writes match_graph.json,
// match_graph.graphml, wcds.json and clusters.json into the output folder.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "core/check.h"
#include "core/timer.h"
#include "features/database.h"
#include "parallel/match_graph.h"
#include "parallel/normalized_cut.h"
#include "parallel/wcds.h"
#include "tools/command.h"
#include "tools/option_flags.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

namespace fs = std::filesystem;

struct GraphCommandOptions {
  std::string database_path;
  std::string output_dir;
  MatchGraphOptions graph;
  WcdsOptions wcds;
  NormalizedCutOptions clustering;
};

const OutputFolderKind kGraphOutput{
    "graph", {"match_graph.json", "match_graph.graphml", "wcds.json", "clusters.json"}, {"match_graph.json", "wcds.json"}};

void WriteText(const fs::path& path, const std::string& text) { WriteTextAtomically(path.string(), text); }

int Run(const GraphCommandOptions& o) {
  o.graph.Check();
  o.wcds.Check();
  o.clustering.Check();
  RequireInputFile("--database", o.database_path);
  CheckOutputFolder("--output", o.output_dir, kGraphOutput, {o.database_path});
  Timer timer;
  const Database db(o.database_path, DatabaseMode::kReadOnly);
  MarkOutputFolder(o.output_dir, kGraphOutput);
  const MatchGraph graph = LoadMatchGraph(db, o.graph, MakeProgress());
  const auto components = ConnectedComponents(graph);
  const WcdsResult wcds = ExtractWcds(graph, o.wcds);
  const ClusteringResult clusters = NormalizedCutClustering(graph, o.clustering);
  const fs::path dir(o.output_dir);
  WriteText(dir / "match_graph.json", MatchGraphToJson(graph).dump(1));
  WriteText(dir / "match_graph.graphml", MatchGraphToGraphML(graph));
  WriteText(dir / "wcds.json", WcdsToJson(graph, wcds, o.wcds).dump(1));
  WriteText(dir / "clusters.json", ClustersToJson(graph, clusters, o.clustering).dump(1));
  size_t min_size = clusters.clusters.empty() ? 0 : graph.NumVertices(), max_size = 0;
  for (const auto& c : clusters.clusters) {
    min_size = std::min(min_size, c.size());
    max_size = std::max(max_size, c.size());
  }
  std::printf("graph: %zu images, %zu edges (>= %d inliers), %zu components (largest %zu)\n", graph.NumVertices(),
              graph.edges.size(), o.graph.min_num_inliers, components.size(),
              components.empty() ? size_t{0} : components.front().size());
  std::printf("graph: WCDS %zu images (%.1f%%, R_vw %.2f); %zu clusters of %zu..%zu images (limit %d); %.1f s -> %s\n",
              wcds.vertices.size(), 100 * wcds.selected_ratio, o.wcds.vertex_weight_ratio, clusters.clusters.size(),
              min_size, max_size, o.clustering.cluster_size, timer.ElapsedSeconds(), o.output_dir.c_str());
  return 0;
}

const RegisterCommand kRegisterGraph(
    {"graph", "Build the weighted match graph, its WCDS and normalized-cut clusters", [](CLI::App& app) {
       auto o = std::make_shared<GraphCommandOptions>();
       app.add_option("--database", o->database_path, "Workspace database with verified matches")->required();
       app.add_option("--output", o->output_dir, "Folder for match_graph.json/.graphml, wcds.json, clusters.json")
           ->required();
       AddFieldFlags(app, &o->graph, MatchGraphFieldFlags());
       AddFieldFlags(app, &o->wcds, WcdsFieldFlags());
       AddFieldFlags(app, &o->clustering, ClusteringFieldFlags());
       AddThreadsOption(app, &o->graph.num_threads);
       return [o]() { return Run(*o); };
     },
     JoinFlagNames({FieldFlagNames<MatchGraphOptions>(MatchGraphFieldFlags()),
                    FieldFlagNames<WcdsOptions>(WcdsFieldFlags()),
                    FieldFlagNames<NormalizedCutOptions>(ClusteringFieldFlags())})});

}  // namespace
}  // namespace psfm::cli
