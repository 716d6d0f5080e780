// `psfm synth-block`: a synthetic UAV block at track level (no images): writes DIR/database.db
// (cameras, images, keypoints, descriptors, matches with outliers, two-view geometries),
// DIR/ground_truth/ (COLMAP binary + text model, points.ply, synth_block.json with the GSD and
// the generator figures). See synth/synthetic_block.h.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "core/check.h"
#include "core/timer.h"
#include "features/database.h"
#include "scene/colmap_io.h"
#include "scene/ply.h"
#include "synth/synthetic_block.h"
#include "tools/command.h"
#include "tools/field_flags.h"
#include "tools/option_flags.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

namespace fs = std::filesystem;

struct SynthBlockCommandOptions {
  std::string output_dir;
  std::string rig = "nadir";
  bool no_distortion = false;
  bool overwrite = false;
  SyntheticBlockOptions block;
};

nlohmann::json StatsJson(const SyntheticBlock& b) {
  const SyntheticBlockStats& s = b.stats;
  return {{"gsd_m", b.gsd_m},
          {"num_images", s.num_images},
          {"num_points3D", s.num_points3D},
          {"num_observations", s.num_observations},
          {"num_keypoints", s.num_keypoints},
          {"num_pairs", s.num_pairs},
          {"num_true_matches", s.num_true_matches},
          {"num_outlier_matches", s.num_outlier_matches},
          {"generation_seconds", s.seconds},
          {"rig", b.options.rig == RigType::kOblique5 ? "oblique" : "nadir"},
          {"flight_height_m", b.options.flight_height_m},
          {"noise_px", b.options.noise_px},
          {"outlier_ratio", b.options.outlier_ratio},
          {"seed", b.options.seed}};
}

int Run(SynthBlockCommandOptions& o) {
  if (o.rig == "oblique") o.block.rig = RigType::kOblique5;
  else if (o.rig == "nadir") o.block.rig = RigType::kNadir;
  else throw InputError("--rig must be 'nadir' or 'oblique', got '" + o.rig + "'");
  o.block.distortion = !o.no_distortion;
  o.block.Check();
  // Output: new, empty or an earlier psfm synth-block output (whose database.db and ground_truth/
  // are replaced; --overwrite is no longer needed). The database is written under a temporary
  // name and renamed, so an interrupted run leaves the earlier one.
  const OutputFolderKind kind{"synth-block",
                              {"database.db", "database.db-wal", "database.db-shm", "database.db-journal", "ground_truth"},
                              {"database.db", "ground_truth"}};
  CheckOutputFolder("--output", o.output_dir, kind, {});
  const fs::path out(o.output_dir);
  const fs::path db_path = out / "database.db";
  Timer timer;
  const SyntheticBlock block = GenerateSyntheticBlock(o.block);
  const double gen_s = timer.ElapsedSeconds();
  MarkOutputFolder(out.string(), kind);
  WriteFileAtomically(db_path.string(), [&](const std::string& tmp) {
    {
      Database db(tmp);
      WriteSyntheticBlockToDatabase(block, &db);
    }
    // A journal left by an interrupted earlier run belongs to the old database, not to this one.
    std::error_code ec;
    for (const char* suffix : {"-wal", "-shm", "-journal"}) fs::remove(db_path.string() + suffix, ec);
  });
  const fs::path gt = out / "ground_truth";
  WriteColmapModel(block.ground_truth, gt.string(), ColmapFormat::kBoth);
  WriteFileAtomically((gt / "points.ply").string(), [&](const std::string& tmp) { WritePly(block.ground_truth, tmp); });
  WriteTextAtomically((gt / "synth_block.json").string(), StatsJson(block).dump(2) + "\n");
  const SyntheticBlockStats& s = block.stats;
  std::printf("synth-block: %zu images (%s rig), %zu points, %zu observations, %zu pairs (%zu true + %zu outlier matches)\n",
              s.num_images, o.rig.c_str(), s.num_points3D, s.num_observations, s.num_pairs, s.num_true_matches,
              s.num_outlier_matches);
  std::printf("synth-block: GSD %.2f cm, generated in %.1f s, written in %.1f s to %s\n", 100 * block.gsd_m, gen_s,
              timer.ElapsedSeconds() - gen_s, out.string().c_str());
  return 0;
}

const RegisterCommand kRegisterSynthBlock(
    {"synth-block", "Generate a synthetic UAV block (tracks, no images) with ground truth", [](CLI::App& app) {
       auto o = std::make_shared<SynthBlockCommandOptions>();
       app.add_option("--output", o->output_dir, "Output folder: database.db and ground_truth/ (COLMAP model)")
           ->required();
       AddFieldFlags(app, &o->block, BlockSizeFieldFlags());
       app.add_option("--rig", o->rig, "Camera rig: nadir (one camera) or oblique (nadir + four 45° cameras)");
       AddFieldFlags(app, &o->block, BlockFieldFlags());
       app.add_option("--height", o->block.flight_height_m)->group("");  // deprecated: pixels in synth
       app.add_flag("--no-distortion", o->no_distortion, "Pinhole cameras without Brown distortion");
       AddThreadsOption(app, &o->block.num_threads);
       AddFieldFlags(app, &o->block, BlockSeedFieldFlags());
       app.add_flag("--overwrite", o->overwrite)->group("");  // deprecated: an earlier output is replaced anyway
       return [o]() { return Run(*o); };
     },
     JoinFlagNames({FieldFlagNames<SyntheticBlockOptions>(BlockSizeFieldFlags()),
                    FieldFlagNames<SyntheticBlockOptions>(BlockFieldFlags()),
                    FieldFlagNames<SyntheticBlockOptions>(BlockSeedFieldFlags())})});

}  // namespace
}  // namespace psfm::cli
