// A small PLY reader written from the format's description (ascii and binary_little_endian,
// scalar and list properties), independent of PCL's: the second reader the exports are
// checked with.
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace opo::test {

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  struct Property {
    std::string name, type, list_count_type;  // list_count_type empty: a scalar
  };
  std::vector<Property> properties;
  std::vector<std::vector<double>> scalars;           // per row: the scalar properties in order
  std::vector<std::vector<std::vector<double>>> lists;  // per row: the list properties in order
  int index(const std::string& property) const {
    int k = 0;
    for (const auto& p : properties) {
      if (!p.list_count_type.empty()) continue;
      if (p.name == property) return k;
      ++k;
    }
    return -1;
  }
};

struct Ply {
  std::string format;
  std::vector<PlyElement> elements;
  const PlyElement* element(const std::string& name) const {
    for (const auto& e : elements)
      if (e.name == name) return &e;
    return nullptr;
  }
};

inline std::size_t ply_type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

inline double ply_read_binary(std::istream& in, const std::string& t) {
  unsigned char b[8] = {0};
  in.read(reinterpret_cast<char*>(b), static_cast<std::streamsize>(ply_type_size(t)));
  auto as = [&](auto v) {
    std::memcpy(&v, b, sizeof(v));
    return static_cast<double>(v);
  };
  if (t == "char" || t == "int8") return as(std::int8_t());
  if (t == "uchar" || t == "uint8") return as(std::uint8_t());
  if (t == "short" || t == "int16") return as(std::int16_t());
  if (t == "ushort" || t == "uint16") return as(std::uint16_t());
  if (t == "int" || t == "int32") return as(std::int32_t());
  if (t == "uint" || t == "uint32") return as(std::uint32_t());
  if (t == "float" || t == "float32") return as(float());
  return as(double());
}

// Empty format on failure; *error says why.
inline Ply read_ply(const std::string& path, std::string* error) {
  Ply ply;
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line != "ply") {
    *error = "no ply magic";
    return {};
  }
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") ls >> ply.format;
    else if (word == "element") {
      PlyElement e;
      ls >> e.name >> e.count;
      ply.elements.push_back(e);
    } else if (word == "property") {
      PlyElement::Property p;
      std::string type;
      ls >> type;
      if (type == "list") ls >> p.list_count_type >> p.type >> p.name;
      else {
        p.type = type;
        ls >> p.name;
      }
      if (ply.elements.empty() || ply_type_size(p.type) == 0) {
        *error = "bad property line: " + line;
        return {};
      }
      ply.elements.back().properties.push_back(p);
    } else if (word == "end_header") break;
  }
  if (ply.format != "ascii" && ply.format != "binary_little_endian") {
    *error = "unsupported format '" + ply.format + "'";
    return {};
  }
  const bool binary = ply.format != "ascii";
  for (auto& e : ply.elements) {
    for (std::size_t r = 0; r < e.count; ++r) {
      std::vector<double> scalars;
      std::vector<std::vector<double>> lists;
      std::istringstream row;
      if (!binary) {
        std::getline(in, line);
        row.str(line);
      }
      std::istream& src = binary ? static_cast<std::istream&>(in) : static_cast<std::istream&>(row);
      auto value = [&](const std::string& t) {
        if (binary) return ply_read_binary(src, t);
        double v = 0;
        src >> v;
        return v;
      };
      for (const auto& p : e.properties) {
        if (p.list_count_type.empty()) {
          scalars.push_back(value(p.type));
        } else {
          const std::size_t n = static_cast<std::size_t>(value(p.list_count_type));
          std::vector<double> l;
          for (std::size_t k = 0; k < n; ++k) l.push_back(value(p.type));
          lists.push_back(l);
        }
      }
      if (!src) {
        *error = "element " + e.name + " row " + std::to_string(r) + ": truncated";
        return {};
      }
      e.scalars.push_back(scalars);
      e.lists.push_back(lists);
    }
  }
  return ply;
}

}  // namespace opo::test
