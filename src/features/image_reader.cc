#include "features/image_reader.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/check.h"

namespace psfm {
namespace {

std::vector<uint8_t> ReadAllBytes(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return {};
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
}

// Walks the JPEG marker segments up to the first SOS, then scans the entropy-coded data for EOI
// (FF D9). Embedded thumbnails sit inside APPn segments, which are skipped by their length.
bool JpegHasEoiAfterScan(const std::vector<uint8_t>& b) {
  size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) return false;
    const uint8_t marker = b[i + 1];
    if (marker == 0xFF) { ++i; continue; }               // fill byte
    if (marker == 0xD9) return true;                       // EOI without a scan
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) { i += 2; continue; }
    const size_t length = (static_cast<size_t>(b[i + 2]) << 8) | b[i + 3];
    if (length < 2) return false;
    if (marker == 0xDA) {  // SOS: entropy-coded data follows the header
      for (size_t j = i + 2 + length; j + 1 < b.size(); ++j)
        if (b[j] == 0xFF && b[j + 1] == 0xD9) return true;
      return false;
    }
    i += 2 + length;
  }
  return false;
}

void SilenceOpenCvLogging() {
  static const bool done = [] {
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    return true;
  }();
  (void)done;
}

// Why a camera of a camera file cannot be a real camera ("" when it can): the principal point
// outside the image, an aspect ratio fy/fx outside [0.5, 2], tangential terms above 0.1, or a
// radial distortion that, up to the image corner, folds over (r_d = r (1 + k1 r^2 + k2 r^4 +
// k3 r^6) not increasing) or scales radii by more than 50% (e.g. k1 = 5).
std::string PhysicalCameraProblem(const Camera& c) {
  std::ostringstream s;
  if (!(c.cx() >= 0 && c.cx() <= c.width && c.cy() >= 0 && c.cy() <= c.height)) {
    s << "principal point (" << c.cx() << ", " << c.cy() << ") is outside the " << c.width << "x" << c.height
      << " image";
    return s.str();
  }
  const double aspect = c.fy() / c.fx();
  if (!(aspect >= 0.5 && aspect <= 2)) {
    s << "fy / fx = " << aspect << " (pixels far from square; expected 0.5 .. 2)";
    return s.str();
  }
  if (std::abs(c.params[kP1]) > 0.1 || std::abs(c.params[kP2]) > 0.1) {
    s << "tangential distortion p1 = " << c.params[kP1] << ", p2 = " << c.params[kP2] << " (|p| > 0.1 is not physical)";
    return s.str();
  }
  // Normalized radius of the farthest image corner (distorted coordinates).
  double corner = 0;
  for (double u : {0.0, static_cast<double>(c.width)})
    for (double v : {0.0, static_cast<double>(c.height)})
      corner = std::max(corner, std::hypot((u - c.cx()) / c.fx(), (v - c.cy()) / c.fy()));
  const double k1 = c.params[kK1], k2 = c.params[kK2], k3 = c.params[kK3];
  double previous = 0;
  for (int i = 1; i <= 4000; ++i) {
    const double r = 2.0 * corner * i / 4000, r2 = r * r;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double rd = r * radial;
    if (rd <= previous || std::abs(radial - 1) > 0.5) {
      s << "radial distortion k1 = " << k1 << ", k2 = " << k2 << ", k3 = " << k3 << " is not physical: "
        << (rd <= previous ? "it folds the image over" : "it scales radii by " + std::to_string(radial))
        << " before the image corner";
      return s.str();
    }
    if (rd >= corner) return "";
    previous = rd;
  }
  return "";
}

}  // namespace

bool IsTruncatedJpeg(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  unsigned char magic[2] = {};
  if (!file.read(reinterpret_cast<char*>(magic), 2) || magic[0] != 0xFF || magic[1] != 0xD8) return false;
  file.close();
  return !JpegHasEoiAfterScan(ReadAllBytes(path));
}

std::optional<GrayImage> ReadGrayImage(const std::string& path, std::string* error) {
  SilenceOpenCvLogging();
  auto fail = [&](const std::string& why) -> std::optional<GrayImage> {
    if (error != nullptr) *error = why;
    return std::nullopt;
  };
  if (IsTruncatedJpeg(path)) return fail("truncated JPEG (no end-of-image marker)");
  cv::Mat mat;
  try {
    mat = cv::imread(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    return fail(std::string("cannot decode: ") + e.what());
  }
  if (mat.empty()) return fail("not an image OpenCV can decode (or unreadable)");
  PSFM_CHECK(mat.type() == CV_8UC1);
  GrayImage image;
  image.width = mat.cols;
  image.height = mat.rows;
  image.pixels.resize(static_cast<size_t>(mat.cols) * mat.rows);
  for (int y = 0; y < mat.rows; ++y)
    std::copy(mat.ptr<uint8_t>(y), mat.ptr<uint8_t>(y) + mat.cols, image.pixels.begin() + static_cast<size_t>(y) * mat.cols);
  return image;
}

std::vector<Camera> ReadCamerasText(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw InputError("camera file " + path + ": cannot open");
  return ParseCamerasText(file, path);
}

std::vector<Camera> ParseCamerasText(std::istream& file, const std::string& path) {
  std::vector<Camera> cameras;
  std::map<camera_t, int> seen;
  std::string line;
  for (int line_no = 1; std::getline(file, line); ++line_no) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string where = "camera file " + path + ":" + std::to_string(line_no) + ": ";
    std::istringstream in(line);
    long long id = 0;
    std::string model;
    int width = 0, height = 0;
    if (!(in >> id >> model >> width >> height))
      throw InputError(where + "expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS..., got \"" + line + "\"");
    if (id < 1 || id >= static_cast<long long>(kInvalidCameraId) || width <= 0 || height <= 0)
      throw InputError(where + "camera id must be >= 1 and width, height positive");
    std::vector<double> params;
    std::string token;
    while (in >> token) {
      try {
        size_t used = 0;
        params.push_back(std::stod(token, &used));
        if (used != token.size()) throw std::invalid_argument(token);
      } catch (const std::exception&) {
        throw InputError(where + "parameter \"" + token + "\" is not a number");
      }
    }
    if (ColmapModelId(model) < 0) throw InputError(where + "unknown camera model " + model);
    if (!seen.emplace(static_cast<camera_t>(id), line_no).second)
      throw InputError(where + "duplicate camera id " + std::to_string(id));
    try {
      cameras.push_back(CameraFromColmap(static_cast<camera_t>(id), model, width, height, params));
    } catch (const InputError& e) {
      throw InputError(where + e.what());
    }
    const std::string problem = PhysicalCameraProblem(cameras.back());
    if (!problem.empty()) throw InputError(where + "camera " + std::to_string(id) + ": " + problem);
  }
  if (cameras.empty()) throw InputError("camera file " + path + ": no camera lines");
  return cameras;
}

Camera CenteredPinholeCamera(int width, int height, double focal_px) {
  return Camera::Pinhole(kInvalidCameraId, width, height, focal_px, focal_px, 0.5 * (width - 1),
                         0.5 * (height - 1));
}

}  // namespace psfm
