#include "scene/ply.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/check.h"

namespace psfm {
namespace {

struct PlyProperty {
  std::string name;
  int bytes = 0;        // size in the binary encoding
  bool is_float = false;
  bool is_signed = false;
};

bool ParseType(const std::string& t, PlyProperty* p) {
  static const struct { const char* a; const char* b; int bytes; bool f, s; } kTypes[] = {
      {"char", "int8", 1, false, true},     {"uchar", "uint8", 1, false, false},  {"short", "int16", 2, false, true},
      {"ushort", "uint16", 2, false, false}, {"int", "int32", 4, false, true},    {"uint", "uint32", 4, false, false},
      {"float", "float32", 4, true, true},  {"double", "float64", 8, true, true}};
  for (const auto& k : kTypes)
    if (t == k.a || t == k.b) {
      p->bytes = k.bytes;
      p->is_float = k.f;
      p->is_signed = k.s;
      return true;
    }
  return false;
}

double DecodeBinary(const char* d, const PlyProperty& p) {
  switch (p.bytes) {
    case 1: return p.is_signed ? double(*reinterpret_cast<const int8_t*>(d)) : double(*reinterpret_cast<const uint8_t*>(d));
    case 2: {
      uint16_t v;
      std::memcpy(&v, d, 2);
      return p.is_signed ? double(static_cast<int16_t>(v)) : double(v);
    }
    case 4: {
      if (p.is_float) {
        float f;
        std::memcpy(&f, d, 4);
        return f;
      }
      uint32_t v;
      std::memcpy(&v, d, 4);
      return p.is_signed ? double(static_cast<int32_t>(v)) : double(v);
    }
    default: {
      double v;
      std::memcpy(&v, d, 8);
      return v;
    }
  }
}

}  // namespace

void WritePly(const std::vector<PlyPoint>& points, const std::string& path, PlyFormat format) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError("cannot write '" + path + "'");
  out << "ply\nformat " << (format == PlyFormat::kAscii ? "ascii" : "binary_little_endian") << " 1.0\n"
      << "comment written by psfm\n"
      << "element vertex " << points.size() << "\n"
      << "property double x\nproperty double y\nproperty double z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  if (format == PlyFormat::kAscii) {
    char line[160];
    for (const auto& p : points) {
      std::snprintf(line, sizeof(line), "%.17g %.17g %.17g %d %d %d\n", p.xyz.x(), p.xyz.y(), p.xyz.z(), int(p.rgb[0]),
                    int(p.rgb[1]), int(p.rgb[2]));
      out << line;
    }
  } else {
    std::string buf;
    buf.reserve(points.size() * 27);
    for (const auto& p : points) {
      buf.append(reinterpret_cast<const char*>(p.xyz.data()), 24);
      buf.append(reinterpret_cast<const char*>(p.rgb.data()), 3);
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  }
  out.close();
  if (!out) throw InputError("error while writing '" + path + "'");
}

void WritePly(const Reconstruction& rec, const std::string& path, PlyFormat format) {
  std::vector<point3D_t> ids;
  for (const auto& kv : rec.points3D) ids.push_back(kv.first);
  std::sort(ids.begin(), ids.end());
  std::vector<PlyPoint> points;
  points.reserve(ids.size());
  for (point3D_t id : ids) points.push_back({rec.points3D.at(id).xyz, rec.points3D.at(id).color});
  WritePly(points, path, format);
}

std::vector<PlyPoint> ReadPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open '" + path + "'");
  return ParsePly(in, path);
}

std::vector<PlyPoint> ParsePly(std::istream& in, const std::string& path) {
  auto fail = [&](size_t line, const std::string& msg) -> InputError {
    return InputError(path + ":" + std::to_string(line) + ": " + msg);
  };
  std::string line;
  size_t line_no = 0;
  bool ascii = false, in_vertex = false, seen_vertex = false;
  size_t num_vertices = 0;
  std::vector<PlyProperty> props;
  while (true) {
    if (!std::getline(in, line)) throw fail(line_no, "header ends before end_header");
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream s(line);
    std::string key;
    s >> key;
    if (line_no == 1) {
      if (key != "ply") throw fail(1, "not a PLY file (missing 'ply' magic)");
      continue;
    }
    if (key == "end_header") break;
    if (key == "comment" || key == "obj_info" || key.empty()) continue;
    if (key == "format") {
      std::string f;
      s >> f;
      if (f == "ascii") ascii = true;
      else if (f != "binary_little_endian") throw fail(line_no, "unsupported format '" + f + "'");
    } else if (key == "element") {
      std::string name;
      long long count = -1;
      if (!(s >> name >> count) || count < 0) throw fail(line_no, "bad element count");
      if (name == "vertex") {
        if (seen_vertex) throw fail(line_no, "duplicate vertex element");
        seen_vertex = in_vertex = true;
        num_vertices = static_cast<size_t>(count);
      } else {
        if (!seen_vertex && count > 0) throw fail(line_no, "element '" + name + "' before vertex is not supported");
        in_vertex = false;
      }
    } else if (key == "property") {
      if (!in_vertex) continue;
      std::string type, name;
      s >> type >> name;
      PlyProperty p;
      p.name = name;
      if (type == "list" || !ParseType(type, &p)) throw fail(line_no, "unsupported vertex property type '" + type + "'");
      props.push_back(p);
    } else {
      throw fail(line_no, "unknown header keyword '" + key + "'");
    }
  }
  int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1;
  for (size_t k = 0; k < props.size(); ++k) {
    const std::string& n = props[k].name;
    int* slot = n == "x" ? &ix : n == "y" ? &iy : n == "z" ? &iz : n == "red" ? &ir : n == "green" ? &ig
              : n == "blue" ? &ib : nullptr;
    if (slot) *slot = static_cast<int>(k);
  }
  if (ix < 0 || iy < 0 || iz < 0) throw fail(line_no, "vertex element lacks x, y or z");
  // The count comes from the file: grow with the data read rather than allocating it up front.
  std::vector<PlyPoint> points;
  points.reserve(std::min<size_t>(num_vertices, 1 << 16));
  std::vector<double> values(props.size());
  size_t record_bytes = 0;
  for (const auto& p : props) record_bytes += p.bytes;
  std::string record(record_bytes, '\0');
  for (size_t v = 0; v < num_vertices; ++v) {
    if (ascii) {
      if (!std::getline(in, line)) throw fail(line_no, "file ends after " + std::to_string(v) + " vertices");
      ++line_no;
      std::istringstream s(line);
      for (double& x : values)
        if (!(s >> x)) throw fail(line_no, "expected " + std::to_string(props.size()) + " vertex values");
    } else {
      if (!in.read(&record[0], static_cast<std::streamsize>(record_bytes)))
        throw InputError(path + ": binary data ends after " + std::to_string(v) + " of " + std::to_string(num_vertices) +
                         " vertices");
      size_t off = 0;
      for (size_t k = 0; k < props.size(); ++k) {
        values[k] = DecodeBinary(record.data() + off, props[k]);
        off += props[k].bytes;
      }
    }
    PlyPoint& point = points.emplace_back();
    point.xyz = Eigen::Vector3d(values[ix], values[iy], values[iz]);
    const int rgb_idx[3] = {ir, ig, ib};
    for (int c = 0; c < 3; ++c)  // NaN colours (float properties) read as 0, not as an undefined cast
      if (rgb_idx[c] >= 0 && !std::isnan(values[rgb_idx[c]]))
        point.rgb[c] = static_cast<uint8_t>(std::clamp(values[rgb_idx[c]], 0.0, 255.0));
  }
  return points;
}

}  // namespace psfm
