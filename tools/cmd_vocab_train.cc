// `psfm vocab-train`: trains a vocabulary tree (hierarchical k-means, retrieval/vocab_tree.h) on
// a seeded sample of the top-scale descriptors of a database's images, sets the idf weights
// from those images, and writes the versioned binary tree file.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/check.h"
#include "core/timer.h"
#include "features/database.h"
#include "retrieval/pair_selection.h"
#include "retrieval/vocab_tree.h"
#include "tools/command.h"
#include "tools/field_flags.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

struct VocabTrainCommandOptions {
  std::string database_path;
  std::string output_path;
  int num_features = 1500;  // top-scale features per image
  AutoTreeOptions train;
};

int Run(VocabTrainCommandOptions o) {
  o.train.adapt_depth = false;
  o.train.Check();
  if (o.num_features < 1) throw InputError("--num-features must be >= 1");
  RequireInputFile("--database", o.database_path);
  // An earlier tree is recognised by the magic bytes of the tree file format.
  CheckOutputFile("--output", o.output_path, "vocab-train",
                  [](const std::filesystem::path& p) { return FileStartsWith(p, "PSFMVOCT"); }, {o.database_path});
  Timer timer;
  const ProgressCallback progress = MakeProgress();
  const Database db(o.database_path, DatabaseMode::kReadOnly);
  std::vector<Descriptors> descriptors;
  const std::vector<ImageRecord> images = db.ReadAllImages();
  for (size_t i = 0; i < images.size(); ++i) {
    ReportProgress(progress, "Read features", i + 1, images.size());
    const image_t id = images[i].image_id;
    if (!db.ExistsDescriptors(id) || !db.ExistsKeypoints(id)) continue;
    descriptors.push_back(SelectTopScaleFeatures(db.ReadKeypoints(id), db.ReadDescriptors(id), o.num_features));
  }
  if (descriptors.empty()) throw InputError("database '" + o.database_path + "' has no image with features");
  VocabTree tree = TrainTreeOnSample(descriptors, o.train, progress);
  std::vector<std::vector<word_t>> words;
  for (const Descriptors& d : descriptors) words.push_back(tree.Quantize(d));
  tree.ComputeIdf(words);
  WriteFileAtomically(o.output_path, [&](const std::string& tmp) { tree.Write(tmp); });
  std::printf("vocab-train: %zu words (%zu nodes, branching %d, depth %d) from %zu images in %.1f s -> %s\n",
              tree.NumWords(), tree.NumNodes(), tree.branching(), tree.depth(), descriptors.size(),
              timer.ElapsedSeconds(), o.output_path.c_str());
  return 0;
}

// The training options `vocab-train` exposes (tools/field_flags.h).
const std::vector<FieldFlag>& TrainFieldFlags() {
  static const std::vector<FieldFlag> table = {
      {"tree.branching", "--branching", "Children per node (k of the k-means)"},
      {"tree.depth", "--depth", "Levels below the root (words <= branching^depth)"},
      {"max_descriptors", "--max-descriptors", "Descriptors sampled (uniformly, seeded) for training"},
      {"tree.max_iterations", "--max-iterations", "Lloyd iterations per k-means"},
      {"tree.seed", "--seed", "Random seed (sampling and k-means++)"},
  };
  return table;
}

const RegisterCommand kRegisterVocabTrain(
    {"vocab-train", "Train a vocabulary tree on a database's descriptors", [](CLI::App& app) {
       auto o = std::make_shared<VocabTrainCommandOptions>();
       app.add_option("--database", o->database_path, "Workspace database (SQLite, COLMAP schema)")->required();
       app.add_option("--output", o->output_path, "Vocabulary tree file to write")->required();
       AddFieldFlags(app, &o->train, TrainFieldFlags());
       app.add_option("--num-features", o->num_features, "Largest-scale features per image used for training")
           ->capture_default_str();
       AddThreadsOption(app, &o->train.tree.num_threads);
       return [o]() { return Run(*o); };
     },
     FieldFlagNames<AutoTreeOptions>(TrainFieldFlags())});

}  // namespace
}  // namespace psfm::cli
