// `psfm extract`: SIFT (RootSIFT) features of every image of a folder into the workspace
// database. Re-running skips the images already done; bad files are listed and skipped.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "core/check.h"
#include "features/database.h"
#include "features/extraction.h"
#include "tools/command.h"
#include "tools/option_flags.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

struct ExtractCommandOptions {
  std::string image_dir;
  std::string database_path;
  ExtractionOptions extraction;
};

int RunExtract(const ExtractCommandOptions& o) {
  o.extraction.Check();
  RequireInputFolder("--images", o.image_dir);
  if (!o.extraction.camera_file.empty()) RequireInputFile("--camera", o.extraction.camera_file);
  // The database is created, or one that exists is added to: it must be an SQLite database.
  std::error_code ec;
  if (std::filesystem::is_regular_file(o.database_path, ec) && !IsSqliteFile(o.database_path))
    throw InputError("--database " + o.database_path +
                     " exists and is not an SQLite database; psfm extract adds to a database and never writes over "
                     "other files");
  CheckOutputFile("--database", o.database_path, "extract", IsSqliteFile, {o.image_dir, o.extraction.camera_file});
  Database database(o.database_path, DatabaseMode::kCreate);
  database.QuickCheck();
  const ExtractionSummary s = ExtractFeatures(o.image_dir, &database, o.extraction, MakeProgress());
  for (const auto& [name, reason] : s.failed) Warn("skipped " + name + ": " + reason);
  for (const std::string& warning : s.warnings) Warn(warning);
  char line[512];
  std::snprintf(line, sizeof(line),
                "extract: %zu files, %zu images extracted (%zu features, %.0f per image), %zu already in the "
                "database, %zu skipped, %zu new cameras, %.1f s (%.2f images/s)",
                s.num_files, s.num_extracted, s.num_features,
                s.num_extracted > 0 ? static_cast<double>(s.num_features) / s.num_extracted : 0.0,
                s.num_already_done, s.failed.size(), s.num_cameras_created, s.seconds,
                s.seconds > 0 ? s.num_extracted / s.seconds : 0.0);
  std::printf("%s\n", line);
  // Nothing usable at all is a failure; some bad files among good ones are not.
  return s.num_extracted + s.num_already_done > 0 ? 0 : 1;
}

const RegisterCommand kRegisterExtract({"extract", "Extract SIFT features of an image folder into a database",
                                        [](CLI::App& app) {
  auto o = std::make_shared<ExtractCommandOptions>();
  app.add_option("--images", o->image_dir, "Image folder (searched recursively; names are relative paths)")
      ->required();
  app.add_option("--database", o->database_path, "Workspace database (COLMAP schema), created if missing")
      ->required();
  AddFieldFlags(app, &o->extraction, ExtractionFieldFlags());
  AddThreadsOption(app, &o->extraction.num_threads);
  return [o]() { return RunExtract(*o); };
}, FieldFlagNames<ExtractionOptions>(ExtractionFieldFlags())});

}  // namespace
}  // namespace psfm::cli
