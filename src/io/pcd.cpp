// PCD v0.7 (PCL's format): a text header, then ascii rows, packed binary rows,
// or LZF-compressed field-major columns.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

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

const Field* fieldNamed(const Header& h, const std::string& field) {
  for (const auto& f : h.fields)
    if (f.name == field) return &f;
  return nullptr;
}

const Field& findField(const Header& h, const std::string& field, const std::string& name) {
  const Field* f = fieldNamed(h, field);
  if (!f) fail(name, "has no '" + field + "' field");
  if (f->type != 'F' || (f->size != 4 && f->size != 8)) fail(name, "field '" + field + "' is not float32/float64");
  return *f;
}

template <typename T>
double as(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return double(v);
}

// One value of a field (its first, where COUNT > 1), exactly as a double.
double readScalar(const char* p, const Field& f) {
  switch (f.type == 'F' ? f.size : f.type == 'U' ? 10 + f.size : 20 + f.size) {
    case 4:
      return as<float>(p);
    case 8:
      return as<double>(p);
    case 11:
      return as<std::uint8_t>(p);
    case 12:
      return as<std::uint16_t>(p);
    case 14:
      return as<std::uint32_t>(p);
    case 18:
      return as<std::uint64_t>(p);
    case 21:
      return as<std::int8_t>(p);
    case 22:
      return as<std::int16_t>(p);
    case 24:
      return as<std::int32_t>(p);
    case 28:
      return as<std::int64_t>(p);
    default:
      return std::nan("");  // float16 and the like: not a PCL type
  }
}

// The values of `fields` (a point's row after row) for every point.
using Fields = std::vector<const Field*>;

std::vector<double> parseAscii(const std::string& bytes, std::size_t pos, const Header& h, const Fields& fields,
                               const std::string& name) {
  std::size_t columns = 0;
  std::vector<std::size_t> col(fields.size());
  for (const auto& f : h.fields) {
    for (std::size_t k = 0; k < fields.size(); ++k)
      if (&f == fields[k]) col[k] = columns;
    columns += f.count;
  }
  // An ascii row has at least 2 bytes per column: a bound for the allocation.
  if (h.points > (bytes.size() - pos) / (2 * columns) + 1)
    fail(name, "claims " + std::to_string(h.points) + " points but holds far fewer bytes");
  std::vector<double> out;
  out.reserve(h.points * fields.size());
  std::string line;
  std::size_t rows = 0;
  while (rows < h.points && text::nextLine(bytes, pos, line)) {
    const auto w = text::split(line);
    if (w.empty()) continue;
    if (w.size() != columns)
      fail(name, "row " + std::to_string(rows) + " has " + std::to_string(w.size()) + " values, expected " +
                     std::to_string(columns));
    for (std::size_t k = 0; k < fields.size(); ++k) {
      double v;
      // PCL writes "nan" for missing points; strtod accepts it.
      if (!text::parseDouble(w[col[k]], v)) fail(name, "row " + std::to_string(rows) + " has a non-number");
      out.push_back(v);
    }
    ++rows;
  }
  if (rows != h.points)
    fail(name, "is truncated: " + std::to_string(rows) + " of " + std::to_string(h.points) + " points");
  return out;
}

std::vector<double> parseBinary(const char* data, std::size_t available, const Header& h, const Fields& fields,
                                const std::string& name) {
  if (h.row_bytes == 0 || h.points > available / h.row_bytes)
    fail(name, "is truncated: " + std::to_string(h.points) + " points need " + std::to_string(h.points * h.row_bytes) +
                   " bytes, " + std::to_string(available) + " present");
  std::vector<double> out;
  out.reserve(h.points * fields.size());
  for (std::size_t i = 0; i < h.points; ++i)
    for (const Field* f : fields) out.push_back(readScalar(data + i * h.row_bytes + f->offset, *f));
  return out;
}

std::vector<double> parseCompressed(const std::string& bytes, std::size_t pos, const Header& h, const Fields& fields,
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
  std::vector<double> out;
  out.reserve(h.points * fields.size());
  for (std::size_t i = 0; i < h.points; ++i)
    for (const Field* f : fields)
      out.push_back(readScalar(columns.data() + f->offset * h.points + i * f->size * f->count, *f));
  return out;
}

}  // namespace

namespace {
std::vector<double> parseValues(const std::string& bytes, std::size_t pos, const Header& h, const Fields& fields,
                                const std::string& name) {
  if (pos > bytes.size()) pos = bytes.size();
  if (h.data == "ascii") return parseAscii(bytes, pos, h, fields, name);
  if (h.data == "binary") return parseBinary(bytes.data() + pos, bytes.size() - pos, h, fields, name);
  if (h.data == "binary_compressed") return parseCompressed(bytes, pos, h, fields, name);
  fail(name, "has unknown DATA type '" + h.data + "'");
}

// Three float fields of every point (x y z, or PCL's normal_x normal_y normal_z), as a cloud.
PointCloud parseFields(const std::string& bytes, const std::string& name, const char* const fields[3]) {
  std::size_t pos = 0;
  const Header h = parseHeader(bytes, name, pos);
  const Fields xyz = {&findField(h, fields[0], name), &findField(h, fields[1], name), &findField(h, fields[2], name)};
  const std::vector<double> v = parseValues(bytes, pos, h, xyz, name);
  PointCloud cloud;
  cloud.reserve(h.points);
  for (std::size_t i = 0; i < h.points; ++i) cloud.push_back(float(v[3 * i]), float(v[3 * i + 1]), float(v[3 * i + 2]));
  return cloud;
}
}  // namespace

PointCloud parsePcd(const std::string& bytes, const std::string& name) {
  static const char* const xyz[3] = {"x", "y", "z"};
  return parseFields(bytes, name, xyz);
}

std::vector<float> parsePcdTimes(const std::string& bytes, const std::string& name) {
  std::size_t pos = 0;
  const Header h = parseHeader(bytes, name, pos);
  const Field* time = nullptr;
  for (const char* n : {"time", "t", "timestamp", "time_stamp", "offset_time"})
    if (!time) time = fieldNamed(h, n);
  if (!time) return {};
  const std::vector<double> v = parseValues(bytes, pos, h, {time}, name);
  double first = std::numeric_limits<double>::infinity(), last = -first;
  for (double x : v) {
    if (!std::isfinite(x)) fail(name, "field '" + time->name + "' holds a non-finite time");
    first = std::min(first, x), last = std::max(last, x);
  }
  // A sweep lasts well under 10 s: a longer span is in nanoseconds.
  const double unit = last - first > 10.0 ? 1e-9 : 1.0;
  std::vector<float> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = float((v[i] - first) * unit);
  return out;
}

std::vector<Eigen::Vector3f> parsePcdNormals(const std::string& bytes, const std::string& name) {
  static const char* const normal[3] = {"normal_x", "normal_y", "normal_z"};
  const PointCloud n = parseFields(bytes, name, normal);
  std::vector<Eigen::Vector3f> out(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) out[i] = n.point(i);
  return out;
}

}  // namespace fpps
