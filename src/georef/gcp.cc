#include "georef/gcp.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "core/check.h"
#include "core/strings.h"

namespace psfm {
namespace {

bool SkipLine(const std::string& trimmed) { return trimmed.empty() || trimmed[0] == '#'; }

// Parses a finite double occupying the whole token.
bool ParseDouble(const std::string& token, double* value) {
  const char* begin = token.c_str();
  char* end = nullptr;
  *value = std::strtod(begin, &end);
  return end != begin && *end == '\0' && std::isfinite(*value);
}

[[noreturn]] void LineError(const std::string& source, int line, const std::string& what) {
  throw InputError(source + ":" + std::to_string(line) + ": " + what);
}

struct ParsedLine {
  Eigen::Vector3d xyz;
  GcpObservation observation;
  std::string name;  // empty if unnamed
};

ParsedLine ParseObservationLine(const std::string& text, const std::string& source, int line) {
  std::istringstream fields(text);
  std::vector<std::string> tokens;
  for (std::string t; fields >> t;) tokens.push_back(t);
  if (tokens.size() < 6) {
    LineError(source, line,
              "expected 'geo_x geo_y geo_z im_x im_y image_name [gcp_name]', got " + std::to_string(tokens.size()) +
                  " field(s)");
  }
  static const char* kFieldNames[5] = {"geo_x", "geo_y", "geo_z", "im_x", "im_y"};
  double v[5];
  for (int i = 0; i < 5; ++i) {
    if (!ParseDouble(tokens[i], &v[i])) {
      LineError(source, line, std::string(kFieldNames[i]) + " '" + tokens[i] + "' is not a finite number");
    }
  }
  ParsedLine parsed;
  parsed.xyz = Eigen::Vector3d(v[0], v[1], v[2]);
  parsed.observation.xy = Eigen::Vector2d(v[3], v[4]);
  parsed.observation.image_name = tokens[5];
  parsed.observation.line = line;
  if (tokens.size() >= 7) parsed.name = tokens[6];
  return parsed;
}

}  // namespace

int GcpList::Find(const std::string& name) const {
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

GcpList ParseGcpList(std::istream& in, const std::string& source) {
  GcpList gcps;
  gcps.source = source;
  std::map<std::string, size_t> by_name;
  std::map<std::tuple<double, double, double>, size_t> unnamed_by_xyz;
  std::map<std::string, int> first_line;
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string text = Trim(raw);
    if (SkipLine(text)) continue;
    if (gcps.crs.empty()) {
      gcps.crs = text;
      continue;
    }
    ParsedLine parsed = ParseObservationLine(text, source, line);
    size_t index;
    if (parsed.name.empty()) {
      const auto key = std::make_tuple(parsed.xyz.x(), parsed.xyz.y(), parsed.xyz.z());
      auto it = unnamed_by_xyz.find(key);
      if (it == unnamed_by_xyz.end()) {
        parsed.name = "gcp_" + std::to_string(unnamed_by_xyz.size() + 1);
        if (by_name.count(parsed.name)) {
          LineError(source, line, "unnamed point would be called '" + parsed.name + "', which a named point uses");
        }
        it = unnamed_by_xyz.emplace(key, gcps.points.size()).first;
        gcps.points.push_back({parsed.name, parsed.xyz, {}});
        by_name[parsed.name] = it->second;
        first_line[parsed.name] = line;
      }
      index = it->second;
    } else {
      auto it = by_name.find(parsed.name);
      if (it == by_name.end()) {
        it = by_name.emplace(parsed.name, gcps.points.size()).first;
        gcps.points.push_back({parsed.name, parsed.xyz, {}});
        first_line[parsed.name] = line;
      } else if ((gcps.points[it->second].xyz - parsed.xyz).cwiseAbs().maxCoeff() > 1e-9) {
        LineError(source, line,
                  "GCP '" + parsed.name + "' has different coordinates than on line " +
                      std::to_string(first_line[parsed.name]));
      }
      index = it->second;
    }
    gcps.points[index].observations.push_back(parsed.observation);
  }
  if (gcps.crs.empty()) throw InputError(source + ": empty GCP file (the first line must name the coordinate system)");
  if (gcps.points.empty()) throw InputError(source + ": no GCP observation lines after the coordinate system line");
  return gcps;
}

GcpList ReadGcpList(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open GCP file '" + path + "'");
  return ParseGcpList(in, path);
}

void WriteGcpList(const GcpList& gcps, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write GCP file '" + path + "'");
  out << gcps.crs << "\n";
  char buf[512];
  for (const auto& p : gcps.points) {
    for (const auto& o : p.observations) {
      std::snprintf(buf, sizeof(buf), "%.4f %.4f %.4f %.3f %.3f %s %s\n", p.xyz.x(), p.xyz.y(), p.xyz.z(), o.xy.x(),
                    o.xy.y(), o.image_name.c_str(), p.name.c_str());
      out << buf;
    }
  }
  if (!out) throw InputError("error writing GCP file '" + path + "'");
}

std::vector<std::string> ParseControlList(std::istream& in, const std::string& source) {
  std::vector<std::string> names;
  std::set<std::string> seen;
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string name = Trim(raw);
    if (SkipLine(name)) continue;
    if (name.find_first_of(" \t") != std::string::npos) {
      LineError(source, line, "expected one GCP name per line, got '" + name + "'");
    }
    if (seen.insert(name).second) names.push_back(name);
  }
  return names;
}

std::vector<std::string> ReadControlList(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open control list '" + path + "'");
  return ParseControlList(in, path);
}

}  // namespace psfm
