// exiv2 adapter (the only file that includes exiv2). exiv2 0.27 uses std::auto_ptr in its
// headers; the deprecation warnings are silenced around the include only.
#include "features/exif.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <mutex>

#include "features/image_reader.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#include <exiv2/exiv2.hpp>
#pragma GCC diagnostic pop

namespace psfm {
namespace {

void MuteExiv2() {
  static std::once_flag once;
  std::call_once(once, [] { Exiv2::LogMsg::setLevel(Exiv2::LogMsg::mute); });
}

std::optional<double> RationalAt(const Exiv2::ExifData& data, const char* key, long n = 0) {
  const auto it = data.findKey(Exiv2::ExifKey(key));
  if (it == data.end() || it->count() <= n) return std::nullopt;
  const Exiv2::Rational r = it->toRational(n);
  if (r.second == 0) return std::nullopt;
  return static_cast<double>(r.first) / r.second;
}

std::optional<long> LongAt(const Exiv2::ExifData& data, const char* key) {
  const auto it = data.findKey(Exiv2::ExifKey(key));
  if (it == data.end() || it->count() == 0) return std::nullopt;
  return it->toLong(0);
}

std::optional<std::string> StringAt(const Exiv2::ExifData& data, const char* key) {
  const auto it = data.findKey(Exiv2::ExifKey(key));
  if (it == data.end()) return std::nullopt;
  return it->toString();
}

// Degrees from EXIF's (deg, min, sec) rationals and an 'N'/'S' or 'E'/'W' reference.
std::optional<double> GpsAngle(const Exiv2::ExifData& data, const char* key, const char* ref_key,
                               char negative_ref) {
  const auto d = RationalAt(data, key, 0), m = RationalAt(data, key, 1), s = RationalAt(data, key, 2);
  if (!d) return std::nullopt;
  double deg = *d + m.value_or(0) / 60.0 + s.value_or(0) / 3600.0;
  const auto ref = StringAt(data, ref_key);
  if (ref && !ref->empty() && (*ref)[0] == negative_ref) deg = -deg;
  return deg;
}

// Unsigned rational approximation with a fixed denominator (EXIF stores positive rationals).
Exiv2::URational ToURational(double v, uint32_t denominator) {
  return {static_cast<uint32_t>(std::lround(std::abs(v) * denominator)), denominator};
}

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && (std::isspace(static_cast<unsigned char>(s[b])) || s[b] == '\0')) ++b;
  while (e > b && (std::isspace(static_cast<unsigned char>(s[e - 1])) || s[e - 1] == '\0')) --e;
  return s.substr(b, e - b);
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

struct SensorEntry {
  const char* make;   // lower case; matched as a prefix of the EXIF make ("canon" matches "Canon Inc.")
  const char* model;  // lower case, exact
  double width_mm;    // sensor long side
};

// Manufacturers' sensor sizes: 1/2.3" = 6.17 mm, 1/2" = 6.4 mm, 1/1.7" = 7.44 mm, 1" = 13.2 mm,
// 4/3" = 17.3 mm, APS-C (Sony) = 23.5 mm, full frame = 35.9 mm.
constexpr SensorEntry kSensors[] = {
    {"dji", "fc300s", 6.17},  {"dji", "fc300x", 6.17},   {"dji", "fc300c", 6.17},  {"dji", "fc330", 6.17},
    {"dji", "fc220", 6.17},   {"dji", "fc2103", 6.17},   {"dji", "fc7203", 6.17},  {"dji", "fc7303", 6.17},
    {"dji", "fc3170", 6.4},   {"dji", "fc6310", 13.2},   {"dji", "fc6310s", 13.2}, {"dji", "fc6310r", 13.2},
    {"dji", "fc6510", 13.2},  {"dji", "fc3411", 13.2},   {"dji", "l1d-20c", 13.2}, {"hasselblad", "l1d-20c", 13.2},
    {"dji", "fc6520", 17.3},  {"dji", "fc6540", 23.5},   {"dji", "m3e", 17.3},     {"dji", "zenmusep1", 35.9},
    {"sony", "dsc-rx100", 13.2}, {"sony", "dsc-rx100m2", 13.2}, {"sony", "dsc-rx100m3", 13.2},
    {"sony", "dsc-rx100m4", 13.2}, {"sony", "dsc-rx1rm2", 35.9}, {"sony", "ilce-6000", 23.5},
    {"sony", "ilce-5100", 23.5}, {"sony", "ilce-7r", 35.9}, {"sony", "ilce-7rm2", 35.9}, {"sony", "nex-5n", 23.4},
    {"canon", "canon powershot a3300 is", 6.17}, {"canon", "canon powershot s100", 7.44},
    {"canon", "canon powershot s110", 7.44}, {"canon", "canon powershot sx260 hs", 6.17},
    {"canon", "canon powershot g9 x", 13.2},
};

}  // namespace

std::optional<double> SensorWidthMm(const std::string& make, const std::string& model) {
  const std::string mk = Lower(Trim(make)), md = Lower(Trim(model));
  if (mk.empty() || md.empty()) return std::nullopt;
  for (const SensorEntry& e : kSensors)
    if (mk.compare(0, std::char_traits<char>::length(e.make), e.make) == 0 && md == e.model) return e.width_mm;
  return std::nullopt;
}

const char* FocalSourceName(FocalSource source) {
  switch (source) {
    case FocalSource::kSensorTable: return "EXIF focal length and sensor-width table";
    case FocalSource::kFocalPlane: return "EXIF focal length and focal-plane resolution";
    case FocalSource::k35mm: return "EXIF 35 mm equivalent focal length";
    case FocalSource::kDefault: break;
  }
  return "default 1.2 x max side";
}

namespace {

// The fields psfm uses from an opened image (readMetadata may throw on a corrupt block).
ImageExif ExifOfImage(Exiv2::Image* image) {
  ImageExif exif;
  if (image == nullptr) return exif;
  image->readMetadata();
  const Exiv2::ExifData& data = image->exifData();
  if (data.empty()) return exif;
  exif.make = Trim(StringAt(data, "Exif.Image.Make").value_or(""));
  exif.model = Trim(StringAt(data, "Exif.Image.Model").value_or(""));
  exif.lens_model = Trim(StringAt(data, "Exif.Photo.LensModel").value_or(""));
  exif.focal_length_mm = RationalAt(data, "Exif.Photo.FocalLength");
  if (const auto f35 = LongAt(data, "Exif.Photo.FocalLengthIn35mmFilm"); f35 && *f35 > 0)
    exif.focal_length_35mm = static_cast<double>(*f35);
  if (const auto res = RationalAt(data, "Exif.Photo.FocalPlaneXResolution"); res && *res > 0) {
    // FocalPlaneResolutionUnit: 2 inch (default), 3 cm, 4 mm, 5 um.
    const long unit = LongAt(data, "Exif.Photo.FocalPlaneResolutionUnit").value_or(2);
    const double unit_mm = unit == 3 ? 10.0 : unit == 4 ? 1.0 : unit == 5 ? 1e-3 : 25.4;
    exif.focal_plane_px_per_mm = *res / unit_mm;
    exif.focal_plane_reference_width_px =
        static_cast<int>(LongAt(data, "Exif.Photo.PixelXDimension").value_or(0));
  }
  const auto lat = GpsAngle(data, "Exif.GPSInfo.GPSLatitude", "Exif.GPSInfo.GPSLatitudeRef", 'S');
  const auto lon = GpsAngle(data, "Exif.GPSInfo.GPSLongitude", "Exif.GPSInfo.GPSLongitudeRef", 'W');
  if (lat && lon) {
    double alt = RationalAt(data, "Exif.GPSInfo.GPSAltitude").value_or(std::nan(""));
    if (LongAt(data, "Exif.GPSInfo.GPSAltitudeRef").value_or(0) == 1) alt = -alt;
    exif.gps = Eigen::Vector3d(*lat, *lon, alt);
  }
  return exif;
}

}  // namespace

ImageExif ReadImageExif(const std::string& path) {
  MuteExiv2();
  try {
    return ExifOfImage(Exiv2::ImageFactory::open(path).get());
  } catch (const std::exception&) {
    return {};  // not an image exiv2 knows, or a corrupt EXIF block: no metadata
  }
}

ImageExif ParseImageExif(const uint8_t* data, size_t size) {
  MuteExiv2();
  try {
    return ExifOfImage(Exiv2::ImageFactory::open(data, static_cast<long>(size)).get());
  } catch (const std::exception&) {
    return {};
  }
}

bool WriteImageExif(const std::string& path, const ImageExif& exif) {
  MuteExiv2();
  try {
    auto image = Exiv2::ImageFactory::open(path);
    if (image.get() == nullptr) return false;
    image->readMetadata();
    Exiv2::ExifData& data = image->exifData();
    if (!exif.make.empty()) data["Exif.Image.Make"] = exif.make;
    if (!exif.model.empty()) data["Exif.Image.Model"] = exif.model;
    if (!exif.lens_model.empty()) data["Exif.Photo.LensModel"] = exif.lens_model;
    if (exif.focal_length_mm) data["Exif.Photo.FocalLength"] = ToURational(*exif.focal_length_mm, 1000);
    if (exif.focal_length_35mm)
      data["Exif.Photo.FocalLengthIn35mmFilm"] = static_cast<uint16_t>(std::lround(*exif.focal_length_35mm));
    if (exif.focal_plane_px_per_mm) {
      data["Exif.Photo.FocalPlaneXResolution"] = ToURational(*exif.focal_plane_px_per_mm, 1000);
      data["Exif.Photo.FocalPlaneYResolution"] = ToURational(*exif.focal_plane_px_per_mm, 1000);
      data["Exif.Photo.FocalPlaneResolutionUnit"] = static_cast<uint16_t>(4);
      if (exif.focal_plane_reference_width_px > 0)
        data["Exif.Photo.PixelXDimension"] = static_cast<uint32_t>(exif.focal_plane_reference_width_px);
    }
    if (exif.gps) {
      auto put_angle = [&](const char* key, const char* ref_key, double deg, const char* pos, const char* neg) {
        const double a = std::abs(deg);
        const double d = std::floor(a), m = std::floor((a - d) * 60), s = ((a - d) * 60 - m) * 60;
        Exiv2::URationalValue value;
        value.value_ = {ToURational(d, 1), ToURational(m, 1), ToURational(s, 100000)};
        data[key] = value;
        data[ref_key] = std::string(deg < 0 ? neg : pos);
      };
      put_angle("Exif.GPSInfo.GPSLatitude", "Exif.GPSInfo.GPSLatitudeRef", (*exif.gps)[0], "N", "S");
      put_angle("Exif.GPSInfo.GPSLongitude", "Exif.GPSInfo.GPSLongitudeRef", (*exif.gps)[1], "E", "W");
      if (std::isfinite((*exif.gps)[2])) {
        data["Exif.GPSInfo.GPSAltitude"] = ToURational((*exif.gps)[2], 1000);
        data["Exif.GPSInfo.GPSAltitudeRef"] = std::string((*exif.gps)[2] < 0 ? "1" : "0");
      }
    }
    image->writeMetadata();
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::optional<double> FocalLengthPxFromExif(const ImageExif& exif, int width, int height) {
  std::optional<double> focal;
  if (exif.focal_length_mm && exif.focal_plane_px_per_mm) {
    double f = *exif.focal_length_mm * *exif.focal_plane_px_per_mm;
    if (exif.focal_plane_reference_width_px > 0) f *= static_cast<double>(width) / exif.focal_plane_reference_width_px;
    focal = f;
  } else if (exif.focal_length_35mm) {
    focal = *exif.focal_length_35mm / 36.0 * std::max(width, height);
  }
  if (focal && !(std::isfinite(*focal) && *focal > 0)) focal.reset();
  return focal;
}

FocalPrior FocalPriorFromExif(const ImageExif& exif, int width, int height) {
  FocalPrior prior;
  if (exif.focal_length_mm) {
    if (const auto sensor = SensorWidthMm(exif.make, exif.model)) {
      const double f = *exif.focal_length_mm / *sensor * std::max(width, height);
      if (std::isfinite(f) && f > 0) return {f, FocalSource::kSensorTable};
    }
  }
  if (const auto f = FocalLengthPxFromExif(exif, width, height)) {
    const bool plane = exif.focal_length_mm && exif.focal_plane_px_per_mm;
    return {*f, plane ? FocalSource::kFocalPlane : FocalSource::k35mm};
  }
  prior.focal_px = DefaultFocalLengthPx(width, height);
  return prior;
}

}  // namespace psfm
