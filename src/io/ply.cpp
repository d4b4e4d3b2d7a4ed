// PLY: the vertex element's x y z, from ascii or binary_little_endian files.
#include <cstdint>
#include <cstring>

#include "fpps/io.h"
#include "text_lines.h"

namespace fpps {
namespace {

[[noreturn]] void fail(const std::string& name, const std::string& what) {
  throw IoError(name + ": PLY " + what);
}

struct Property {
  std::string name;
  std::size_t size = 0;
  char kind = 'f';  // 'f' float, 'i' signed, 'u' unsigned
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> properties;
  bool has_list = false;
};

bool scalarType(const std::string& t, Property& p) {
  static const struct {
    const char* name;
    std::size_t size;
    char kind;
  } types[] = {{"char", 1, 'i'},  {"int8", 1, 'i'},    {"uchar", 1, 'u'},  {"uint8", 1, 'u'},
               {"short", 2, 'i'}, {"int16", 2, 'i'},   {"ushort", 2, 'u'}, {"uint16", 2, 'u'},
               {"int", 4, 'i'},   {"int32", 4, 'i'},   {"uint", 4, 'u'},   {"uint32", 4, 'u'},
               {"float", 4, 'f'}, {"float32", 4, 'f'}, {"double", 8, 'f'}, {"float64", 8, 'f'}};
  for (const auto& x : types)
    if (t == x.name) {
      p.size = x.size;
      p.kind = x.kind;
      return true;
    }
  return false;
}

double readBinary(const char* p, const Property& prop) {
  switch (prop.kind == 'f' ? prop.size * 10 : prop.size + (prop.kind == 'u' ? 100 : 0)) {
    case 40: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case 80: {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
    case 1:
      return double(static_cast<std::int8_t>(*p));
    case 101:
      return double(static_cast<std::uint8_t>(*p));
    case 2: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case 102: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case 4: {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case 104: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
  return 0.0;
}

}  // namespace

PointCloud parsePly(const std::string& bytes, const std::string& name) {
  std::size_t pos = 0;
  std::string line;
  if (!text::nextLine(bytes, pos, line) || line != "ply") fail(name, "file does not start with 'ply'");
  std::string format;
  std::vector<Element> elements;
  bool ended = false;
  while (text::nextLine(bytes, pos, line)) {
    const auto w = text::split(line);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      ended = true;
      break;
    }
    if (w[0] == "format") {
      if (w.size() != 3) fail(name, "bad format line");
      format = w[1];
    } else if (w[0] == "element") {
      Element e;
      if (w.size() != 3 || !text::parseSize(w[2], e.count)) fail(name, "bad element line '" + line + "'");
      e.name = w[1];
      elements.push_back(e);
    } else if (w[0] == "property") {
      if (elements.empty()) fail(name, "property before any element");
      Property p;
      if (w.size() == 5 && w[1] == "list") {
        elements.back().has_list = true;
        p.name = w[4];
      } else if (w.size() == 3 && scalarType(w[1], p)) {
        p.name = w[2];
      } else {
        fail(name, "unsupported property '" + line + "'");
      }
      elements.back().properties.push_back(p);
    } else {
      fail(name, "unknown header line '" + w[0] + "'");
    }
  }
  if (!ended) fail(name, "header has no end_header");
  if (format != "ascii" && format != "binary_little_endian")
    fail(name, "format '" + format + "' is not supported (ascii or binary_little_endian)");

  std::size_t vertex = elements.size();
  for (std::size_t i = 0; i < elements.size(); ++i)
    if (elements[i].name == "vertex") vertex = i;
  if (vertex == elements.size()) fail(name, "has no vertex element");
  const Element& v = elements[vertex];
  if (v.has_list) fail(name, "vertex element has a list property (unsupported)");
  int col[3] = {-1, -1, -1};
  std::size_t offsets[3] = {0, 0, 0}, row = 0;
  for (std::size_t i = 0; i < v.properties.size(); ++i) {
    for (int k = 0; k < 3; ++k)
      if (v.properties[i].name == std::string(1, char('x' + k))) {
        col[k] = int(i);
        offsets[k] = row;
      }
    row += v.properties[i].size;
  }
  for (int k = 0; k < 3; ++k)
    if (col[k] < 0) fail(name, std::string("vertex element has no '") + char('x' + k) + "' property");

  PointCloud cloud;
  if (format == "ascii") {
    for (std::size_t e = 0; e < vertex; ++e)  // skip earlier elements, one line each
      for (std::size_t i = 0; i < elements[e].count; ++i)
        if (!text::nextLine(bytes, pos, line)) fail(name, "is truncated in element '" + elements[e].name + "'");
    if (v.count > (bytes.size() - std::min(pos, bytes.size())) / (2 * v.properties.size()) + 1)
      fail(name, "claims " + std::to_string(v.count) + " vertices but holds far fewer bytes");
    cloud.reserve(v.count);
    while (cloud.size() < v.count) {
      if (!text::nextLine(bytes, pos, line))
        fail(name, "is truncated: " + std::to_string(cloud.size()) + " of " + std::to_string(v.count) + " vertices");
      const auto w = text::split(line);
      if (w.size() != v.properties.size())
        fail(name, "vertex " + std::to_string(cloud.size()) + " has wrong value count");
      double xyz[3];
      for (int k = 0; k < 3; ++k)
        if (!text::parseDouble(w[col[k]], xyz[k]))
          fail(name, "vertex " + std::to_string(cloud.size()) + " has a non-number");
      cloud.push_back(float(xyz[0]), float(xyz[1]), float(xyz[2]));
    }
    return cloud;
  }
  // Binary: earlier elements must have fixed-size rows to be skipped.
  for (std::size_t e = 0; e < vertex; ++e) {
    if (elements[e].has_list) fail(name, "element '" + elements[e].name + "' before vertex has a list (unsupported)");
    std::size_t bytes_per = 0;
    for (const auto& p : elements[e].properties) bytes_per += p.size;
    if (bytes_per && elements[e].count > (bytes.size() - pos) / bytes_per) fail(name, "is truncated");
    pos += bytes_per * elements[e].count;
  }
  const std::size_t available = bytes.size() >= pos ? bytes.size() - pos : 0;
  if (row == 0 || v.count > available / row)
    fail(name, "is truncated: " + std::to_string(v.count) + " vertices need " + std::to_string(v.count * row) +
                   " bytes, " + std::to_string(available) + " present");
  cloud.reserve(v.count);
  for (std::size_t i = 0; i < v.count; ++i) {
    const char* r = bytes.data() + pos + i * row;
    cloud.push_back(float(readBinary(r + offsets[0], v.properties[col[0]])),
                    float(readBinary(r + offsets[1], v.properties[col[1]])),
                    float(readBinary(r + offsets[2], v.properties[col[2]])));
  }
  return cloud;
}

}  // namespace fpps
