// PCD v0.7 (PCL's format): a text header, then ascii rows, packed binary rows,
// or LZF-compressed field-major columns.
#include <cstdint>
#include <cstring>

#include "fpps/io.h"
#include "lzf.h"
#include "text_lines.h"

namespace fpps {
namespace {

struct Field {
  std::string name;
  std::size_t size = 4, count = 1, offset = 0;  // offset in a packed row, bytes
  char type = 'F';
};

struct Header {
  std::vector<Field> fields;
  std::size_t width = 0, height = 1, points = 0, row_bytes = 0;
  bool have_points = false;
  std::string data;
};

[[noreturn]] void fail(const std::string& name, const std::string& what) {
  throw IoError(name + ": PCD " + what);
}

Header parseHeader(const std::string& bytes, const std::string& name, std::size_t& pos) {
  Header h;
  std::vector<std::string> names, sizes, types, counts;
  std::string line;
  while (text::nextLine(bytes, pos, line)) {
    const auto w = text::split(line);
    if (w.empty() || w[0][0] == '#') continue;
    const std::vector<std::string> rest(w.begin() + 1, w.end());
    if (w[0] == "VERSION" || w[0] == "VIEWPOINT") continue;
    if (w[0] == "FIELDS" || w[0] == "COLUMNS")
      names = rest;
    else if (w[0] == "SIZE")
      sizes = rest;
    else if (w[0] == "TYPE")
      types = rest;
    else if (w[0] == "COUNT")
      counts = rest;
    else if (w[0] == "WIDTH" && (rest.size() != 1 || !text::parseSize(rest[0], h.width)))
      fail(name, "bad WIDTH");
    else if (w[0] == "HEIGHT" && (rest.size() != 1 || !text::parseSize(rest[0], h.height)))
      fail(name, "bad HEIGHT");
    else if (w[0] == "POINTS") {
      if (rest.size() != 1 || !text::parseSize(rest[0], h.points)) fail(name, "bad POINTS");
      h.have_points = true;
    } else if (w[0] == "DATA") {
      if (rest.size() != 1) fail(name, "bad DATA line");
      h.data = rest[0];
      break;
    } else if (w[0] != "WIDTH" && w[0] != "HEIGHT") {
      fail(name, "unknown header line '" + w[0] + "'");
    }
  }
  if (h.data.empty()) fail(name, "header has no DATA line (not a PCD file?)");
  if (names.empty()) fail(name, "header has no FIELDS");
  if (sizes.size() != names.size() || types.size() != names.size() ||
      (!counts.empty() && counts.size() != names.size()))
    fail(name, "FIELDS, SIZE, TYPE and COUNT disagree in length");
  if (!h.have_points) h.points = h.width * h.height;
  if (h.height != 0 && h.width > SIZE_MAX / h.height) fail(name, "WIDTH x HEIGHT overflows");
  if (h.points != h.width * h.height) fail(name, "WIDTH x HEIGHT does not match POINTS");
  for (std::size_t i = 0; i < names.size(); ++i) {
    Field f;
    f.name = names[i];
    if (!text::parseSize(sizes[i], f.size) || (f.size != 1 && f.size != 2 && f.size != 4 && f.size != 8))
      fail(name, "field '" + f.name + "' has unsupported SIZE " + sizes[i]);
    if (types[i].size() != 1 || std::string("FIU").find(types[i][0]) == std::string::npos)
      fail(name, "field '" + f.name + "' has unknown TYPE " + types[i]);
    f.type = types[i][0];
    if (!counts.empty() && (!text::parseSize(counts[i], f.count) || f.count == 0 || f.count > 1 << 20))
      fail(name, "field '" + f.name + "' has bad COUNT " + counts[i]);
    f.offset = h.row_bytes;
    h.row_bytes += f.size * f.count;
    h.fields.push_back(f);
  }
  return h;
}

const Field& findField(const Header& h, const std::string& field, const std::string& name) {
  for (const auto& f : h.fields)
    if (f.name == field) {
      if (f.type != 'F' || (f.size != 4 && f.size != 8)) fail(name, "field '" + field + "' is not float32/float64");
      return f;
    }
  fail(name, "has no '" + field + "' field");
}

float readScalar(const char* p, const Field& f) {
  if (f.size == 8) {
    double d;
    std::memcpy(&d, p, 8);
    return static_cast<float>(d);
  }
  float v;
  std::memcpy(&v, p, 4);
  return v;
}

PointCloud parseAscii(const std::string& bytes, std::size_t pos, const Header& h, const Field* xyz[3],
                      const std::string& name) {
  std::size_t columns = 0, col[3];
  for (const auto& f : h.fields) {
    for (int k = 0; k < 3; ++k)
      if (&f == xyz[k]) col[k] = columns;
    columns += f.count;
  }
  // An ascii row has at least 2 bytes per column: a bound for the allocation.
  if (h.points > (bytes.size() - pos) / (2 * columns) + 1)
    fail(name, "claims " + std::to_string(h.points) + " points but holds far fewer bytes");
  PointCloud cloud;
  cloud.reserve(h.points);
  std::string line;
  while (cloud.size() < h.points && text::nextLine(bytes, pos, line)) {
    const auto w = text::split(line);
    if (w.empty()) continue;
    if (w.size() != columns)
      fail(name, "row " + std::to_string(cloud.size()) + " has " + std::to_string(w.size()) + " values, expected " +
                     std::to_string(columns));
    double v[3];
    for (int k = 0; k < 3; ++k) {
      // PCL writes "nan" for missing points; strtod accepts it.
      if (!text::parseDouble(w[col[k]], v[k])) fail(name, "row " + std::to_string(cloud.size()) + " has a non-number");
    }
    cloud.push_back(float(v[0]), float(v[1]), float(v[2]));
  }
  if (cloud.size() != h.points)
    fail(name, "is truncated: " + std::to_string(cloud.size()) + " of " + std::to_string(h.points) + " points");
  return cloud;
}

PointCloud parseBinary(const char* data, std::size_t available, const Header& h, const Field* xyz[3],
                       const std::string& name) {
  if (h.row_bytes == 0 || h.points > available / h.row_bytes)
    fail(name, "is truncated: " + std::to_string(h.points) + " points need " + std::to_string(h.points * h.row_bytes) +
                   " bytes, " + std::to_string(available) + " present");
  PointCloud cloud;
  cloud.reserve(h.points);
  for (std::size_t i = 0; i < h.points; ++i) {
    const char* row = data + i * h.row_bytes;
    cloud.push_back(readScalar(row + xyz[0]->offset, *xyz[0]), readScalar(row + xyz[1]->offset, *xyz[1]),
                    readScalar(row + xyz[2]->offset, *xyz[2]));
  }
  return cloud;
}

PointCloud parseCompressed(const std::string& bytes, std::size_t pos, const Header& h, const Field* xyz[3],
                           const std::string& name) {
  if (bytes.size() - pos < 8) fail(name, "binary_compressed data has no size words");
  std::uint32_t compressed = 0, raw = 0;
  std::memcpy(&compressed, bytes.data() + pos, 4);
  std::memcpy(&raw, bytes.data() + pos + 4, 4);
  if (compressed > bytes.size() - pos - 8) fail(name, "binary_compressed length exceeds the file");
  if (h.row_bytes == 0 || std::size_t(raw) != h.points * h.row_bytes)
    fail(name, "binary_compressed size " + std::to_string(raw) + " does not match POINTS x row size");
  std::string columns(raw, '\0');
  if (raw > 0 && lzfDecompress(bytes.data() + pos + 8, compressed, columns.data(), raw) != raw)
    fail(name, "binary_compressed data is corrupt");
  // Field-major: all values of field 0, then field 1, ...
  PointCloud cloud;
  cloud.reserve(h.points);
  for (std::size_t i = 0; i < h.points; ++i) {
    float v[3];
    for (int k = 0; k < 3; ++k) {
      const Field& f = *xyz[k];
      v[k] = readScalar(columns.data() + f.offset * h.points + i * f.size * f.count, f);
    }
    cloud.push_back(v[0], v[1], v[2]);
  }
  return cloud;
}

}  // namespace

namespace {
// Three float fields of every point (x y z, or PCL's normal_x normal_y normal_z), as a cloud.
PointCloud parseFields(const std::string& bytes, const std::string& name, const char* const fields[3]) {
  std::size_t pos = 0;
  const Header h = parseHeader(bytes, name, pos);
  const Field* xyz[3] = {&findField(h, fields[0], name), &findField(h, fields[1], name),
                         &findField(h, fields[2], name)};
  if (pos > bytes.size()) pos = bytes.size();
  if (h.data == "ascii") return parseAscii(bytes, pos, h, xyz, name);
  if (h.data == "binary") return parseBinary(bytes.data() + pos, bytes.size() - pos, h, xyz, name);
  if (h.data == "binary_compressed") return parseCompressed(bytes, pos, h, xyz, name);
  fail(name, "has unknown DATA type '" + h.data + "'");
}
}  // namespace

PointCloud parsePcd(const std::string& bytes, const std::string& name) {
  static const char* const xyz[3] = {"x", "y", "z"};
  return parseFields(bytes, name, xyz);
}

std::vector<Eigen::Vector3f> parsePcdNormals(const std::string& bytes, const std::string& name) {
  static const char* const normal[3] = {"normal_x", "normal_y", "normal_z"};
  const PointCloud n = parseFields(bytes, name, normal);
  std::vector<Eigen::Vector3f> out(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) out[i] = n.point(i);
  return out;
}

}  // namespace fpps
