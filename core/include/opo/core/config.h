// Configuration structs as YAML sections. Every config struct T of opo has, in its module's
// public header,
//   Status T::validate() const;                              // every field in range
//   void read_config(const yaml::Reader& r, T* c);           // keys present in r override *c
//   void write_config(ConfigWriter& w, const T& c);          // every key, re-readable
// all three generated in the module's .cpp from one field list (config_fields.h), so reading,
// writing, range checks and the allowed keys never drift apart. read_config throws
// yaml::ConfigError naming file:line:key for an unknown key, a wrong type or a value out of
// range; callers catch it at the file boundary (read_config_file).
// This header is free of yaml-cpp: yaml::Reader is only declared here.
#pragma once

#include <sstream>
#include <string>

namespace opo {

namespace yaml {
class Reader;
}

// Writes a YAML mapping, one "key: value" line per field, nested sections indented by two.
class ConfigWriter {
 public:
  void value(const char* key, const std::string& text) { os_ << prefix() << key << ": " << text << "\n"; }
  void begin_section(const char* key) {
    os_ << prefix() << key << ":\n";
    ++depth_;
  }
  void end_section() { --depth_; }
  // One element of a list of sections: its first line starts with "- ".
  void begin_item() {
    ++depth_;
    item_ = true;
  }
  void end_item() { --depth_; }
  std::string str() const { return os_.str(); }

 private:
  std::string indent(int depth) const { return std::string(2 * static_cast<std::size_t>(depth), ' '); }
  std::string prefix() {
    if (!item_) return indent(depth_);
    item_ = false;
    return indent(depth_ - 1) + "- ";
  }
  std::ostringstream os_;
  int depth_ = 0;
  bool item_ = false;
};

// The YAML text of a config struct (anything with write_config).
template <class T>
std::string config_to_yaml(const T& c) {
  ConfigWriter w;
  write_config(w, c);
  return w.str();
}

}  // namespace opo
