// `psfm synth`: renders a synthetic UAV survey (images, camera file, ground truth, GCPs in
// OpenDroneMap format, simulated GPS in EXIF) into a new directory. See synth/survey.h.
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "core/check.h"
#include "synth/survey.h"
#include "tools/command.h"
#include "tools/field_flags.h"
#include "tools/option_flags.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

struct SynthCommandOptions {
  std::string output_dir;
  std::string rig = "nadir";
  bool overwrite = false;
  bool no_distortion = false;
  bool no_exif = false;
  double texel_m = 0;  // 0: from the GSD
  SurveyOptions survey;
};

int RunSynth(SynthCommandOptions o) {
  const std::map<std::string, RigType> rigs = {{"nadir", RigType::kNadir}, {"oblique", RigType::kOblique5}};
  if (!rigs.count(o.rig)) throw InputError("--rig must be nadir or oblique, got \"" + o.rig + "\"");
  o.survey.flight.rig = rigs.at(o.rig);
  o.survey.distortion = !o.no_distortion;
  o.survey.write_exif_gps = !o.no_exif;
  if (o.texel_m > 0) {
    o.survey.auto_texel = false;
    o.survey.render.texel_m = o.texel_m;
  }
  o.survey.Check();
  // The survey is written into a temporary folder and swapped in: the output must be new, empty
  // or an earlier survey of psfm synth (replaced; --overwrite is no longer needed).
  const OutputFolderKind kind{"synth", {"images", "cameras.txt", "gcp_list.txt", "control.txt", "ground_truth"},
                              {"images", "cameras.txt", "ground_truth"}, /*replaced_whole=*/true};
  CheckOutputFolder("--output", o.output_dir, kind, {});
  const SurveyReport r = WriteSurvey(o.survey, o.output_dir, /*overwrite=*/true, MakeProgress());
  if (r.success) MarkOutputFolder(r.output_dir, kind);
  char line[768];
  std::snprintf(line, sizeof(line),
                "synth: %d images (%s rig, %dx%d) in %s, GSD %.1f cm, texture %.1f cm/texel, terrain "
                "[%.0f, %.0f] x [%.0f, %.0f] m, %d GCPs with %d image observations; scene %.1f s, render+write "
                "%.1f s (%.2f s/image), total %.1f s",
                r.num_images, o.rig.c_str(), o.survey.flight.image_width, o.survey.flight.image_height,
                r.output_dir.c_str(), 100 * r.gsd_m, 100 * r.texel_m, r.terrain_extent_m[0], r.terrain_extent_m[2],
                r.terrain_extent_m[1], r.terrain_extent_m[3], r.num_gcps, r.num_gcp_observations, r.bake_seconds,
                r.render_seconds, r.num_images > 0 ? r.render_seconds / r.num_images : 0.0, r.total_seconds);
  std::printf("%s\n", line);
  return r.success ? 0 : 1;
}

const RegisterCommand kRegisterSynth({"synth", "Render a synthetic UAV survey with ground truth and GCPs",
                                      [](CLI::App& app) {
  auto o = std::make_shared<SynthCommandOptions>();
  SurveyOptions& s = o->survey;
  app.add_option("--output", o->output_dir,
                 "New survey folder (images/, cameras.txt, gcp_list.txt, control.txt, ground_truth/); an earlier survey of "
      "psfm synth there is replaced")
      ->required();
  app.add_option("--rig", o->rig, "Camera rig: nadir (one camera) or oblique (nadir + four 45 deg cameras)")
      ->capture_default_str();
  AddFieldFlags(app, &s, SurveyFieldFlags());
  app.add_option("--texel-m", o->texel_m, "Baked texture resolution, metres (0: 0.8 x GSD)")->capture_default_str();
  AddFieldFlags(app, &s, SurveyImageFieldFlags());
  app.add_flag("--no-distortion", o->no_distortion, "Pinhole cameras (no Brown distortion)");
  app.add_flag("--no-exif", o->no_exif, "Do not write EXIF GPS / focal length into the JPEGs");
  AddFieldFlags(app, &s, SurveySeedFieldFlags());
  // Deprecated spellings, hidden from --help.
  app.add_option("--overlap-forward", s.flight.forward_overlap)->group("");
  app.add_option("--overlap-side", s.flight.side_overlap)->group("");
  app.add_option("--gcps", s.num_gcps)->group("");        // deprecated: a count here, a file elsewhere
  app.add_option("--control", s.num_control)->group("");  // deprecated: likewise
  AddThreadsOption(app, &s.num_threads, "images rendered in parallel");
  // Deprecated: an earlier survey of psfm synth is replaced without it; nothing else ever is.
  app.add_flag("--overwrite", o->overwrite)->group("");
  return [o]() { return RunSynth(*o); };
},
// The one message naming both GPS sigmas first, then the fields of the tables.
JoinFlagNames({{{"SurveyOptions.gps_sigma_horizontal_m / gps_sigma_vertical_m", "--gps-sigma-m"}},
               FieldFlagNames<SurveyOptions>(SurveyFieldFlags()), FieldFlagNames<SurveyOptions>(SurveyImageFieldFlags()),
               FieldFlagNames<SurveyOptions>(SurveySeedFieldFlags())})});

}  // namespace
}  // namespace psfm::cli
