// `psfm match`: putative matching (exact GEMM or FLANN, ratio test, mutual check) and geometric verification
// of a pair list, into the workspace database. Re-running skips the pairs already verified.
#include <cstdio>
#include <memory>
#include <string>

#include "core/check.h"
#include "core/timer.h"
#include "features/database.h"
#include "features/matcher.h"
#include "features/nearest_neighbors.h"
#include "features/pairs_io.h"
#include "tools/command.h"
#include "tools/field_flags.h"
#include "tools/option_flags.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

constexpr size_t kMaxExhaustiveImages = 50;

struct MatchCommandOptions {
  std::string database_path;
  std::string pairs_path;
  MatchingOptions matching;
  std::string engine = "exact";
};

int RunMatch(MatchCommandOptions o) {
  o.matching.matching.engine = ParseMatcherEngine(o.engine);
  o.matching.Check();
  RequireInputFile("--database", o.database_path);
  if (!IsSqliteFile(o.database_path)) throw InputError("--database " + o.database_path + ": not an SQLite database");
  if (!o.pairs_path.empty()) RequireInputFile("--pairs", o.pairs_path);
  Database database(o.database_path, DatabaseMode::kReadWrite);
  database.QuickCheck();
  ImagePairList pairs;
  if (!o.pairs_path.empty()) {
    pairs = ReadImagePairsFile(o.pairs_path, database);
  } else {
    const size_t n = database.NumImages();
    if (n > kMaxExhaustiveImages)
      throw InputError("database " + o.database_path + " has " + std::to_string(n) + " images: exhaustive matching " +
                       "is only done up to " + std::to_string(kMaxExhaustiveImages) +
                       "; run `psfm pairs --database DB --output pairs.txt` and pass --pairs pairs.txt");
    pairs = ExhaustivePairs(database);
    Info("match: no --pairs given, matching all " + std::to_string(pairs.size()) + " pairs of " +
         std::to_string(n) + " images");
  }
  ResetPeakMemory();
  const MatchingSummary s = MatchAndVerifyPairs(&database, pairs, o.matching, MakeProgress());
  const size_t processed = s.num_pairs_requested - s.num_pairs_skipped;
  std::printf(
      "match: %zu pairs (%zu already verified), %zu processed: %zu verified with >= %d inliers, %zu putative "
      "matches, %zu inliers (%.0f per verified pair), %.1f s (%.2f pairs/s)\n",
      s.num_pairs_requested, s.num_pairs_skipped, processed, s.num_pairs_verified,
      o.matching.verification.min_num_inliers, s.num_matches, s.num_inliers,
      s.num_pairs_verified > 0 ? static_cast<double>(s.num_inliers) / s.num_pairs_verified : 0.0, s.seconds,
      s.seconds > 0 ? processed / s.seconds : 0.0);
  const double busy = s.matching_seconds + s.verification_seconds;
  const bool exact = o.matching.matching.engine == MatcherEngine::kExact;
  std::printf("match: engine %s%s%s, putative matching %.1f thread-s, verification %.1f thread-s (%.0f%% of the stage, "
              "guided matching %.1f thread-s of it), peak memory %.0f MiB\n",
              MatcherEngineName(o.matching.matching.engine), exact ? " kernel " : "", exact ? ExactKernelName() : "",
              s.matching_seconds, s.verification_seconds,
              busy > 0 ? 100.0 * s.verification_seconds / busy : 0.0, s.guided_seconds,
              s.peak_memory_bytes / 1048576.0);
  return 0;
}

const RegisterCommand kRegisterMatch({"match", "Match and geometrically verify image pairs of a database",
                                      [](CLI::App& app) {
  auto o = std::make_shared<MatchCommandOptions>();
  app.add_option("--database", o->database_path, "Workspace database with features (psfm extract)")->required();
  app.add_option("--pairs", o->pairs_path,
                 "Pair list, one \"name1 name2\" line per pair (psfm pairs); none: all pairs if <= 50 images");
  AddThreadsOption(app, &o->matching.num_threads);
  app.add_option("--matcher", o->engine,
                 "Nearest-neighbour engine: exact (blocked GEMM, recall 1) or flann (approximate k-d trees)")
      ->capture_default_str();
  AddFieldFlags(app, &o->matching, MatchFieldFlags());
  return [o]() {
    o->matching.matching.seed = o->matching.verification.seed;
    return RunMatch(*o);
  };
}, FieldFlagNames<MatchingOptions>(MatchFieldFlags())});

}  // namespace
}  // namespace psfm::cli
