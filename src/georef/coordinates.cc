// PROJ adapter (proj.h C API, PROJ >= 8).
#include "georef/coordinates.h"

#include <proj.h>

#include <cctype>
#include <cmath>
#include <sstream>

#include "core/check.h"
#include "core/strings.h"

namespace psfm {
namespace {

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// PROJ strings only denote a CRS (rather than a conversion) with +type=crs.
std::string AsCrsDefinition(const std::string& definition) {
  if (!definition.empty() && definition[0] == '+' && definition.find("+type=crs") == std::string::npos) {
    return definition + " +type=crs";
  }
  return definition;
}

std::string ProjError(PJ_CONTEXT* ctx) {
  const int err = proj_context_errno(ctx);
  const char* msg = err != 0 ? proj_context_errno_string(ctx, err) : nullptr;
  return msg != nullptr ? msg : "unknown error";
}

}  // namespace

std::string NormalizeCrsDefinition(const std::string& text) {
  const std::string trimmed = Trim(text);
  std::istringstream tokens(Upper(trimmed));
  std::string datum, utm, zone;
  tokens >> datum >> utm >> zone;
  if (datum != "WGS84" || utm != "UTM") return trimmed;
  std::string rest;
  const char hemisphere = zone.empty() ? '\0' : zone.back();
  const std::string number = zone.empty() ? "" : zone.substr(0, zone.size() - 1);
  int zone_number = 0;
  bool ok = (hemisphere == 'N' || hemisphere == 'S') && !number.empty() && !(tokens >> rest);
  for (char c : number) ok = ok && std::isdigit(static_cast<unsigned char>(c));
  if (ok) zone_number = std::stoi(number);
  if (!ok || zone_number < 1 || zone_number > 60) {
    throw InputError("malformed coordinate system '" + trimmed + "' (expected e.g. 'WGS84 UTM 32N')");
  }
  return "EPSG:" + std::to_string((hemisphere == 'N' ? 32600 : 32700) + zone_number);
}

std::string UtmCrsForLonLat(double lon_deg, double lat_deg) {
  int zone = static_cast<int>(std::floor((lon_deg + 180.0) / 6.0)) + 1;
  zone = std::min(60, std::max(1, zone));
  return "EPSG:" + std::to_string((lat_deg >= 0 ? 32600 : 32700) + zone);
}

struct CrsTransformer::Impl {
  std::string definition;
  PJ_CONTEXT* ctx = nullptr;
  PJ* transform = nullptr;  // WGS84 (lon, lat) -> CRS, visualisation axis order
  bool geographic = false;
  ~Impl() {
    if (transform != nullptr) proj_destroy(transform);
    if (ctx != nullptr) proj_context_destroy(ctx);
  }
};

CrsTransformer::CrsTransformer(const std::string& crs_definition) : impl_(std::make_unique<Impl>()) {
  impl_->definition = NormalizeCrsDefinition(crs_definition);
  impl_->ctx = proj_context_create();
  PSFM_CHECK(impl_->ctx != nullptr);
  proj_log_level(impl_->ctx, PJ_LOG_NONE);  // library code does not print; errors become exceptions
  const std::string def = AsCrsDefinition(impl_->definition);
  PJ* crs = proj_create(impl_->ctx, def.c_str());
  if (crs == nullptr) {
    throw InputError("unknown coordinate system '" + impl_->definition + "': " + ProjError(impl_->ctx));
  }
  PJ_TYPE type = proj_get_type(crs);
  if (type == PJ_TYPE_BOUND_CRS) {
    PJ* source = proj_get_source_crs(impl_->ctx, crs);
    if (source != nullptr) {
      type = proj_get_type(source);
      proj_destroy(source);
    }
  }
  proj_destroy(crs);
  impl_->geographic = type == PJ_TYPE_GEOGRAPHIC_2D_CRS || type == PJ_TYPE_GEOGRAPHIC_3D_CRS;
  if (!impl_->geographic && type != PJ_TYPE_PROJECTED_CRS && type != PJ_TYPE_COMPOUND_CRS) {
    throw InputError("coordinate system '" + impl_->definition + "' is neither projected nor geographic");
  }
  PJ* raw = proj_create_crs_to_crs(impl_->ctx, "EPSG:4326", def.c_str(), nullptr);
  if (raw == nullptr) {
    throw InputError("no transformation from WGS84 to '" + impl_->definition + "': " + ProjError(impl_->ctx));
  }
  impl_->transform = proj_normalize_for_visualization(impl_->ctx, raw);
  proj_destroy(raw);
  if (impl_->transform == nullptr) {
    throw InputError("no transformation from WGS84 to '" + impl_->definition + "': " + ProjError(impl_->ctx));
  }
}

CrsTransformer::~CrsTransformer() = default;

const std::string& CrsTransformer::definition() const { return impl_->definition; }
bool CrsTransformer::IsGeographic() const { return impl_->geographic; }

Eigen::Vector3d CrsTransformer::FromWgs84(const Eigen::Vector3d& lat_lon_alt) const {
  const PJ_COORD in = proj_coord(lat_lon_alt[1], lat_lon_alt[0], lat_lon_alt[2], 0);
  const PJ_COORD out = proj_trans(impl_->transform, PJ_FWD, in);
  const Eigen::Vector3d xyz(out.xyzt.x, out.xyzt.y, out.xyzt.z);
  if (!xyz.allFinite() || std::abs(xyz.x()) > 1e30 || std::abs(xyz.y()) > 1e30) {
    throw InputError("cannot transform WGS84 position (lat " + std::to_string(lat_lon_alt[0]) + ", lon " +
                     std::to_string(lat_lon_alt[1]) + ") to '" + impl_->definition + "'");
  }
  return xyz;
}

Eigen::Vector3d CrsTransformer::ToWgs84(const Eigen::Vector3d& crs_xyz) const {
  const PJ_COORD in = proj_coord(crs_xyz[0], crs_xyz[1], crs_xyz[2], 0);
  const PJ_COORD out = proj_trans(impl_->transform, PJ_INV, in);
  const Eigen::Vector3d lat_lon_alt(out.lpzt.phi, out.lpzt.lam, out.lpzt.z);
  if (!lat_lon_alt.allFinite() || std::abs(lat_lon_alt.x()) > 90.0 + 1e-9) {
    throw InputError("cannot transform '" + impl_->definition + "' coordinates (" + std::to_string(crs_xyz[0]) + ", " +
                     std::to_string(crs_xyz[1]) + ") to WGS84");
  }
  return lat_lon_alt;
}

Eigen::Vector3d RoundedMeanOffset(const std::vector<Eigen::Vector3d>& crs_points, double round_m) {
  PSFM_CHECK(round_m > 0);
  if (crs_points.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : crs_points) mean += p;
  mean /= static_cast<double>(crs_points.size());
  return Eigen::Vector3d(std::round(mean.x() / round_m) * round_m, std::round(mean.y() / round_m) * round_m, 0.0);
}

std::vector<Eigen::Vector3d> Wgs84ToLocalFrame(const std::vector<Eigen::Vector3d>& lat_lon_alt,
                                               const std::string& crs_definition, LocalFrame* frame) {
  PSFM_CHECK(frame != nullptr);
  std::string crs = crs_definition;
  if (crs.empty()) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : lat_lon_alt) mean += p;
    if (!lat_lon_alt.empty()) mean /= static_cast<double>(lat_lon_alt.size());
    crs = UtmCrsForLonLat(mean[1], mean[0]);
  }
  CrsTransformer transformer(crs);
  if (transformer.IsGeographic()) {
    throw InputError("coordinate system '" + transformer.definition() + "' is geographic; a metric one is needed");
  }
  std::vector<Eigen::Vector3d> out;
  out.reserve(lat_lon_alt.size());
  for (const auto& p : lat_lon_alt) out.push_back(transformer.FromWgs84(p));
  frame->crs = transformer.definition();
  frame->offset = RoundedMeanOffset(out);
  for (auto& p : out) p = frame->ToLocal(p);
  return out;
}

}  // namespace psfm
