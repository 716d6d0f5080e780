#include "synth/survey.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "core/check.h"
#include "core/random.h"
#include "georef/coordinates.h"

namespace psfm {
namespace {

constexpr double kVisibilityToleranceM = 0.05;  // hit must be this close to the GCP centre

// Standard normal from a generator by Box–Muller (platform independent).
double Gaussian(Rng* rng) {
  const double u1 = (static_cast<double>((*rng)() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = static_cast<double>((*rng)() >> 11) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * 3.14159265358979323846 * u2);
}
double Uniform01(Rng* rng) { return static_cast<double>((*rng)() >> 11) * (1.0 / 9007199254740992.0); }

// Camera of the survey: the flight's focal length, principal point near the centre and (if
// requested) a mild Brown distortion like a calibrated UAV camera.
Camera SurveyCamera(const SurveyOptions& o) {
  const int w = o.flight.image_width, h = o.flight.image_height;
  const double f = o.flight.focal_px;
  Camera camera = Camera::Pinhole(1, w, h, f, f, 0.5 * (w - 1) + 0.004 * w, 0.5 * (h - 1) - 0.003 * h);
  if (o.distortion) {
    camera.params[kK1] = -0.06;
    camera.params[kK2] = 0.02;
    camera.params[kP1] = 0.0004;
    camera.params[kP2] = -0.0003;
  }
  return camera;
}

// Bounding rectangle (min x, min y, max x, max y) of what the cameras can see: camera centres
// and the image corners' rays cut with the lowest ground plane, each limited to 2.5 x flight
// height from its camera; plus the margin.
Eigen::Vector4d VisibleExtent(const FlightPlan& plan, const Camera& camera, double min_ground_z, double height_m,
                              double margin_m) {
  Eigen::Vector4d box(1e300, 1e300, -1e300, -1e300);
  auto extend = [&box](const Eigen::Vector3d& p) {
    box[0] = std::min(box[0], p.x()), box[1] = std::min(box[1], p.y());
    box[2] = std::max(box[2], p.x()), box[3] = std::max(box[3], p.y());
  };
  const double reach = 2.5 * height_m;
  for (const auto& im : plan.images) {
    const Eigen::Vector3d c = ProjectionCenter(im.cam_from_world);
    extend(c);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d px((k & 1) ? camera.width - 1 : 0, (k & 2) ? camera.height - 1 : 0);
      const Eigen::Vector3d d = im.cam_from_world.rotation.inverse() * ImageToBearing(camera, px);
      Eigen::Vector2d offset = d.head<2>().normalized() * reach;
      if (d.z() < -1e-6) {
        const Eigen::Vector2d o = d.head<2>() * ((c.z() - min_ground_z) / -d.z());
        if (o.norm() < reach) offset = o;
      }
      extend(Eigen::Vector3d(c.x() + offset.x(), c.y() + offset.y(), 0));
    }
  }
  return box + Eigen::Vector4d(-margin_m, -margin_m, margin_m, margin_m);
}

// Well-spread GCP positions inside the camera-centre rectangle, away from buildings: greedy
// farthest-point selection among seeded random candidates.
std::vector<Eigen::Vector2d> PlaceGcps(const SurveyOptions& o, const FlightPlan& plan, const Terrain& terrain) {
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto& im : plan.images) {
    const Eigen::Vector3d c = ProjectionCenter(im.cam_from_world);
    lo = lo.cwiseMin(c.head<2>());
    hi = hi.cwiseMax(c.head<2>());
  }
  const Eigen::Vector2d inset = 0.05 * (hi - lo);
  lo += inset;
  hi -= inset;
  Rng rng = MakeRng(o.seed, 0x6C90);
  std::vector<Eigen::Vector2d> candidates;
  for (int k = 0; k < 200 * std::max(1, o.num_gcps) && static_cast<int>(candidates.size()) < 50 * o.num_gcps; ++k) {
    const Eigen::Vector2d p(lo.x() + (hi.x() - lo.x()) * Uniform01(&rng), lo.y() + (hi.y() - lo.y()) * Uniform01(&rng));
    if (terrain.BuildingAt(p.x(), p.y(), o.gcp_size_m + 3.0) < 0) candidates.push_back(p);
  }
  std::vector<Eigen::Vector2d> chosen;
  if (candidates.empty()) return chosen;
  std::vector<double> dist(candidates.size(), 1e300);
  size_t next = 0;  // first: the candidate nearest to the south-west corner
  for (size_t k = 0; k < candidates.size(); ++k)
    if ((candidates[k] - lo).norm() < (candidates[next] - lo).norm()) next = k;
  while (static_cast<int>(chosen.size()) < o.num_gcps) {
    chosen.push_back(candidates[next]);
    for (size_t k = 0; k < candidates.size(); ++k) dist[k] = std::min(dist[k], (candidates[k] - candidates[next]).norm());
    next = static_cast<size_t>(std::max_element(dist.begin(), dist.end()) - dist.begin());
    if (dist[next] < o.gcp_size_m) break;  // no more room
  }
  return chosen;
}

// Names of the num_control GCPs (seen in >= 2 images) spanning the largest triangle, then the
// most distant further ones; fewer if fewer qualify.
std::vector<std::string> ChooseControl(const GcpList& gcps, const std::vector<Eigen::Vector3d>& local, int num_control) {
  std::vector<int> ok;
  for (size_t k = 0; k < gcps.points.size(); ++k)
    if (gcps.points[k].observations.size() >= 2) ok.push_back(static_cast<int>(k));
  std::vector<int> pick;
  if (static_cast<int>(ok.size()) <= num_control) {
    pick = ok;
  } else {
    double best = -1;
    std::vector<int> tri;
    for (size_t a = 0; a < ok.size(); ++a)
      for (size_t b = a + 1; b < ok.size(); ++b)
        for (size_t c = b + 1; c < ok.size(); ++c) {
          const Eigen::Vector2d u = (local[ok[b]] - local[ok[a]]).head<2>(), v = (local[ok[c]] - local[ok[a]]).head<2>();
          const double area = std::abs(u.x() * v.y() - u.y() * v.x());
          if (area > best) best = area, tri = {ok[a], ok[b], ok[c]};
        }
    pick = num_control >= 3 ? tri : std::vector<int>(tri.begin(), tri.begin() + num_control);
    while (static_cast<int>(pick.size()) < num_control) {
      int far = -1;
      double far_d = -1;
      for (int k : ok) {
        if (std::find(pick.begin(), pick.end(), k) != pick.end()) continue;
        double d = 1e300;
        for (int p : pick) d = std::min(d, (local[k] - local[p]).norm());
        if (d > far_d) far_d = d, far = k;
      }
      pick.push_back(far);
    }
  }
  std::sort(pick.begin(), pick.end());
  std::vector<std::string> names;
  for (int k : pick) names.push_back(gcps.points[k].name);
  return names;
}

// Ground truth model: exact poses; the GCPs as 3D points observed by the images that see them.
void BuildGroundTruth(Survey* s) {
  Reconstruction& rec = s->ground_truth;
  rec.cameras[s->camera.camera_id] = s->camera;
  for (size_t k = 0; k < s->plan.images.size(); ++k) {
    Image im;
    im.image_id = static_cast<image_t>(k + 1);
    im.camera_id = s->camera.camera_id;
    im.name = s->plan.images[k].name;
    im.registered = true;
    im.cam_from_world = s->plan.images[k].cam_from_world;
    rec.images[im.image_id] = im;
  }
  std::map<std::string, image_t> id_of;
  for (const auto& [id, im] : rec.images) id_of[im.name] = id;
  for (size_t g = 0; g < s->gcps.points.size(); ++g) {
    std::vector<TrackElement> track;
    for (const auto& obs : s->gcps.points[g].observations) {
      Image& im = rec.images.at(id_of.at(obs.image_name));
      Point2D p;
      p.xy = obs.xy;
      track.push_back({im.image_id, static_cast<point2D_t>(im.points2D.size())});
      im.points2D.push_back(p);
    }
    if (track.empty()) continue;
    const point3D_t id = AddPoint3D(&rec, s->gcp_local[g], track);
    rec.points3D.at(id).color = Eigen::Matrix<uint8_t, 3, 1>(255, 0, 255);
    rec.points3D.at(id).error = 0;
  }
}

}  // namespace

void SurveyOptions::Check() const {
  if (num_images < 1) throw InputError("SurveyOptions.num_images must be >= 1");
  flight.Check();
  terrain.Check();
  render.Check();
  if (!(texel_per_gsd > 0)) throw InputError("SurveyOptions.texel_per_gsd must be > 0");
  if (!(terrain_margin_m >= 0)) throw InputError("SurveyOptions.terrain_margin_m must be >= 0");
  if (num_gcps < 0) throw InputError("SurveyOptions.num_gcps must be >= 0");
  if (num_control < 0) throw InputError("SurveyOptions.num_control must be >= 0");
  if (!(gcp_size_m > 0)) throw InputError("SurveyOptions.gcp_size_m must be > 0");
  if (!(gcp_border_px >= 0)) throw InputError("SurveyOptions.gcp_border_px must be >= 0");
  if (!(gps_sigma_horizontal_m >= 0 && gps_sigma_vertical_m >= 0))
    throw InputError("SurveyOptions.gps_sigma_horizontal_m / gps_sigma_vertical_m must be >= 0");
  if (image_format != "jpg" && image_format != "png")
    throw InputError("SurveyOptions.image_format must be \"jpg\" or \"png\", got \"" + image_format + "\"");
  if (jpeg_quality < 1 || jpeg_quality > 100) throw InputError("SurveyOptions.jpeg_quality must be in 1..100");
  if (geo_crs.empty()) throw InputError("SurveyOptions.geo_crs must not be empty");
  if (!(exif_focal_scale >= 0.5 && exif_focal_scale <= 2))
    throw InputError("SurveyOptions.exif_focal_scale must be in [0.5, 2]");
}

void PlanSurvey(const SurveyOptions& options, Survey* s, std::unique_ptr<TerrainRenderer>* renderer_out) {
  options.Check();
  PSFM_CHECK(s != nullptr);
  FlightPlanOptions flight = options.flight;
  flight.image_extension = "." + options.image_format;
  flight.seed = options.seed;
  FitExtentToImageCount(options.num_images, &flight);
  s->plan = PlanFlight(flight);
  s->camera = SurveyCamera(options);
  s->gsd_m = flight.flight_height_m / flight.focal_px;
  TerrainOptions terrain = options.terrain;
  const double margin = options.terrain_margin_m > 0 ? options.terrain_margin_m : 10.0;
  const Eigen::Vector4d box = VisibleExtent(s->plan, s->camera, -0.5 * terrain.relief_m, flight.flight_height_m, margin);
  terrain.min_x_m = box[0], terrain.min_y_m = box[1], terrain.max_x_m = box[2], terrain.max_y_m = box[3];
  s->terrain = MakeTerrain(terrain);

  s->markers.clear();
  for (const auto& xy : PlaceGcps(options, s->plan, s->terrain)) s->markers.push_back({xy, options.gcp_size_m});
  RenderOptions render = options.render;
  if (options.auto_texel) render.texel_m = options.texel_per_gsd * s->gsd_m;
  render.seed = DeriveSeed(options.seed, 0xC0FFEE);
  render.num_threads = options.num_threads;
  auto renderer = std::make_unique<TerrainRenderer>(s->terrain, s->markers, render);

  // GCPs: exact centres on the rendered ground; observations where visible.
  s->gcps = GcpList();
  s->gcps.crs = options.geo_crs;
  s->gcps.source = "synthetic survey";
  s->gcp_local.clear();
  for (size_t g = 0; g < s->markers.size(); ++g) {
    const Eigen::Vector2d xy = s->markers[g].center_xy;
    const Eigen::Vector3d local(xy.x(), xy.y(), renderer->GroundZ(xy.x(), xy.y()));
    GroundControlPoint p;
    char name[32];
    std::snprintf(name, sizeof(name), "gcp%02zu", g + 1);
    p.name = name;
    p.xyz = local + options.geo_offset;
    for (const auto& im : s->plan.images) {
      Eigen::Vector2d px;
      if (renderer->IsVisible(s->camera, im.cam_from_world, local, options.gcp_border_px, kVisibilityToleranceM, &px))
        p.observations.push_back({im.name, px, 0});
    }
    s->gcps.points.push_back(p);
    s->gcp_local.push_back(local);
  }
  s->control = ChooseControl(s->gcps, s->gcp_local, options.num_control);

  // Simulated GPS: exact centre + noise, to WGS84 through the survey CRS.
  CrsTransformer crs(NormalizeCrsDefinition(options.geo_crs));
  s->gps_lat_lon_alt.clear();
  for (size_t k = 0; k < s->plan.images.size(); ++k) {
    Rng rng = MakeRng(options.seed, 0x69500000ULL + k);
    Eigen::Vector3d c = ProjectionCenter(s->plan.images[k].cam_from_world);
    c.x() += options.gps_sigma_horizontal_m * Gaussian(&rng);
    c.y() += options.gps_sigma_horizontal_m * Gaussian(&rng);
    c.z() += options.gps_sigma_vertical_m * Gaussian(&rng);
    s->gps_lat_lon_alt.push_back(crs.ToWgs84(c + options.geo_offset));
  }
  s->ground_truth = Reconstruction();
  BuildGroundTruth(s);
  if (renderer_out != nullptr) *renderer_out = std::move(renderer);
}

}  // namespace psfm
