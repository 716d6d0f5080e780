// `psfm pairs`: selects the image pairs to match (retrieval/pair_selection.h) — vocabulary-tree
// retrieval (default; a tree is trained on the dataset itself when --vocab-tree is not given),
// EXIF GPS neighbours (gps, retrieval/gps_pairs.h), both (their union), exhaustive or
// sequential — and writes them as "name1 name2" lines (features/pairs_io.h).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <memory>
#include <optional>
#include <string>

#include "core/check.h"
#include "core/timer.h"
#include "features/database.h"
#include "features/pairs_io.h"
#include "retrieval/gps_pairs.h"
#include "retrieval/pair_selection.h"
#include "retrieval/vocab_tree.h"
#include "tools/command.h"
#include "tools/option_flags.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

namespace fs = std::filesystem;

struct PairsCommandOptions {
  std::string database_path;
  std::string output_path;
  std::string method = "retrieval";  // retrieval | gps | both | exhaustive | sequential
  std::string vocab_tree_path;       // empty: train on the dataset
  int overlap = 10;                  // sequential window, images
  RetrievalOptions retrieval;
  AutoTreeOptions auto_tree;
  GpsPairOptions gps;
};

// First line of every pair list psfm writes (a comment for the reader), by which an earlier list is
// recognised as psfm's own.
constexpr const char* kPairsHeader = "# psfm pairs:";

int Run(const PairsCommandOptions& o) {
  Timer timer;
  RequireInputFile("--database", o.database_path);
  if (!o.vocab_tree_path.empty()) RequireInputFile("--vocab-tree", o.vocab_tree_path);
  CheckOutputFile("--output", o.output_path, "pairs", [](const fs::path& p) { return FileStartsWith(p, kPairsHeader); },
                  {o.database_path, o.vocab_tree_path});
  const bool retrieval = o.method == "retrieval" || o.method == "both";
  if (retrieval) {
    o.retrieval.Check();
    o.auto_tree.Check();
  }
  if (o.method == "gps" || o.method == "both") o.gps.Check();
  std::optional<VocabTree> tree;
  if (retrieval && !o.vocab_tree_path.empty()) tree = VocabTree::Read(o.vocab_tree_path);
  const Database db(o.database_path, DatabaseMode::kReadOnly);
  ImagePairList pairs;
  std::string detail;
  if (o.method == "exhaustive") {
    std::vector<image_t> ids;
    for (const ImageRecord& r : db.ReadAllImages()) ids.push_back(r.image_id);
    pairs = ExhaustivePairs(ids);
  } else if (o.method == "sequential") {
    pairs = SequentialPairs(db.ReadAllImages(), o.overlap);
    detail = ", overlap " + std::to_string(o.overlap);
  } else if (o.method == "gps") {
    const GpsPairReport report = SelectGpsPairs(db, o.gps);
    if (report.num_images_with_gps < report.num_images)
      Warn(std::to_string(report.num_images - report.num_images_with_gps) + " of " +
           std::to_string(report.num_images) + " images have no GPS and get no pairs (use --method both)");
    pairs = report.pairs;
    detail = ", " + std::to_string(o.gps.num_neighbors) + " nearest + radius " + std::to_string(report.radius_m) +
             " m, " + std::to_string(report.num_images_with_gps) + " images with GPS";
  } else if (o.method == "retrieval" || o.method == "both") {
    const RetrievalReport report =
        SelectRetrievalPairs(db, tree ? &*tree : nullptr, o.retrieval, o.auto_tree, MakeProgress());
    pairs = report.pairs;
    detail = ", top-k " + std::to_string(o.retrieval.top_k) + ", " + std::to_string(report.num_words) + " words" +
             (report.trained_tree ? " (tree trained on this dataset)" : "");
    if (o.method == "both") {
      const GpsPairReport gps = SelectGpsPairs(db, o.gps);
      pairs.insert(pairs.end(), gps.pairs.begin(), gps.pairs.end());
      NormalizePairs(&pairs);
      detail += " + " + std::to_string(gps.pairs.size()) + " GPS neighbour pairs (" +
                std::to_string(pairs.size() - report.pairs.size()) + " new)";
    }
  } else {
    throw InputError("--method must be retrieval, gps, both, exhaustive or sequential, not '" + o.method + "'");
  }
  WriteFileAtomically(o.output_path, [&](const std::string& tmp) {
    WriteImagePairsFile(tmp, pairs, db);
    std::ostringstream text;
    text << kPairsHeader << " " << pairs.size() << " pairs, method " << o.method << ", database " << o.database_path
         << "\n" << std::ifstream(tmp).rdbuf();
    std::ofstream out(tmp, std::ios::trunc);
    out << text.str();
    out.close();
    if (!out) throw InputError("pair list " + tmp + ": write failed");
  });
  std::printf("pairs: %zu pairs for %zu images (%s%s) in %.1f s -> %s\n", pairs.size(), db.NumImages(),
              o.method.c_str(), detail.c_str(), timer.ElapsedSeconds(), o.output_path.c_str());
  return 0;
}

// The option tables of `pairs` beside the retrieval budget (tools/option_flags.h).
const std::vector<FieldFlag>& PairsRetrievalFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"num_features", "--num-features", "Largest-scale features per image used for retrieval"}};
  return table;
}
const std::vector<FieldFlag>& PairsGpsFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"num_neighbors", "--gps-neighbors", "GPS methods: nearest images per image"},
      {"radius_ratio", "--gps-radius-ratio",
       "GPS methods: also every image within this x the median distance to the k-th nearest"},
      {"max_distance_m", "--gps-max-distance", "GPS methods: radius in metres instead of the automatic one (0: automatic)"},
  };
  return table;
}
const std::vector<FieldFlag>& PairsAutoTreeFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"max_descriptors", "--max-descriptors", "Descriptors sampled to train the tree when --vocab-tree is not given"},
      {"tree.seed", "--seed", "Seed of the automatic tree training"},
  };
  return table;
}

const RegisterCommand kRegisterPairs(
    {"pairs", "Select image pairs to match (retrieval, GPS neighbours, both, exhaustive or sequential)", [](CLI::App& app) {
       auto o = std::make_shared<PairsCommandOptions>();
       app.add_option("--database", o->database_path, "Workspace database with features")->required();
       app.add_option("--output", o->output_path, "Pair list to write (\"name1 name2\" per line)")->required();
       app.add_option("--method", o->method,
                      "retrieval | gps (EXIF GPS neighbours) | both (retrieval + GPS) | exhaustive | sequential")
           ->check(CLI::IsMember({"retrieval", "gps", "both", "exhaustive", "sequential"}))
           ->capture_default_str();
       app.add_option("--vocab-tree", o->vocab_tree_path,
                      "Vocabulary tree file from `psfm vocab-train`; none: a tree is trained on this dataset");
       AddFieldFlags(app, &o->retrieval, RetrievalFieldFlags());
       AddFieldFlags(app, &o->retrieval, PairsRetrievalFieldFlags());
       AddFieldFlags(app, &o->gps, PairsGpsFieldFlags());
       app.add_option("--overlap", o->overlap, "Sequential method: pair each image with the next N by name")
           ->capture_default_str();
       AddFieldFlags(app, &o->auto_tree, PairsAutoTreeFieldFlags());
       AddThreadsOption(app, &o->retrieval.num_threads);
       return [o]() {
         o->auto_tree.tree.num_threads = o->retrieval.num_threads;
         o->gps.num_threads = o->retrieval.num_threads;
         return Run(*o);
       };
     },
     JoinFlagNames({FieldFlagNames<RetrievalOptions>(RetrievalFieldFlags()),
                    FieldFlagNames<RetrievalOptions>(PairsRetrievalFieldFlags()),
                    FieldFlagNames<GpsPairOptions>(PairsGpsFieldFlags()),
                    FieldFlagNames<AutoTreeOptions>(PairsAutoTreeFieldFlags()),
                    {{"sequential pairs option overlap", "--overlap"}}})});

}  // namespace
}  // namespace psfm::cli
