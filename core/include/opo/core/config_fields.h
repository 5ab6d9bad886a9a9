// The machinery behind config.h (an adapter header: it includes yaml-cpp through yaml.h, so only
// config .cpp files include it). A config struct's .cpp lists its fields once,
//
//   template <class C, class V> void visit_fields(C& c, V& v) {
//     v("max_range_m", c.max_range_m, config::positive());      // a number with its range
//     v.choice("mode", c.mode, {"aspect_fit", "hinge"});         // an enum by name
//     v("segmentation", c.segmentation);                         // a nested config section
//     v.require(c.max_range_m > c.min_range_m, "max_range_m", "must exceed min_range_m");
//   }
//   OPO_CONFIG_IO(TrackerConfig, visit_fields)
//
// and OPO_CONFIG_IO defines read_config, write_config and T::validate from that list.
#pragma once

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "opo/core/config.h"
#include "opo/core/io.h"
#include "opo/core/status.h"
#include "opo/core/yaml.h"

namespace opo::config {

// An allowed interval for a number; NaN is never inside.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  bool contains(double x) const {
    const bool above = lo_open ? x > lo : x >= lo;
    const bool below = hi_open ? x < hi : x <= hi;
    return above && below;
  }
  std::string describe() const {
    const bool no_lo = std::isinf(lo), no_hi = std::isinf(hi);
    if (no_lo && no_hi) return "finite";
    if (no_hi) return std::string(lo_open ? "> " : ">= ") + format_double(lo);
    if (no_lo) return std::string(hi_open ? "< " : "<= ") + format_double(hi);
    return std::string("in ") + (lo_open ? "(" : "[") + format_double(lo) + ", " + format_double(hi) + (hi_open ? ")" : "]");
  }
};
inline Range any() { return {}; }
inline Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
inline Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
inline Range at_least(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, false}; }
inline Range greater_than(double lo) { return {lo, std::numeric_limits<double>::infinity(), true, false}; }
inline Range in(double lo, double hi) { return {lo, hi, false, false}; }

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};
template <class T>
constexpr bool kIsSection = std::is_class_v<T> && !std::is_same_v<T, std::string> && !IsVector<T>::value;
template <class T>
constexpr bool kIsUnsigned = std::is_unsigned_v<T> && !std::is_same_v<T, bool>;

// Lists the keys a section allows.
struct KeyLister {
  std::vector<std::string> keys;
  template <class T, class... R>
  void operator()(const char* key, T&, R&&...) { keys.emplace_back(key); }
  template <class E>
  void choice(const char* key, E&, std::initializer_list<const char*>) { keys.emplace_back(key); }
  void require(bool, const char*, const char*) {}
};

// Reads the keys present in a section into the struct, checking each value's type and range.
struct FieldReader {
  const yaml::Reader& r;

  template <class T>
  void check(const char* key, T value, const Range& range) const {
    if (!range.contains(static_cast<double>(value)))
      r.child(key).fail("must be " + range.describe() + ", got " + r.child(key).as_string());
  }
  void operator()(const char* key, double& f, const Range& range = any()) const {
    if (!r.has(key)) return;
    f = r.child(key).as_double();
    check(key, f, range);
  }
  void operator()(const char* key, int& f, const Range& range = any()) const {
    if (!r.has(key)) return;
    f = r.child(key).as_int();
    check(key, f, range);
  }
  template <class U, std::enable_if_t<kIsUnsigned<U>, int> = 0>
  void operator()(const char* key, U& f, const Range& range = any()) const {
    if (!r.has(key)) return;
    const yaml::Reader c = r.child(key);
    const std::string s = c.as_string();
    try {
      if (s.empty() || s[0] == '-' || s[0] == '+') throw std::invalid_argument(s);
      std::size_t used = 0;
      const unsigned long long x = std::stoull(s, &used);
      if (used != s.size() || x > std::numeric_limits<U>::max()) throw std::out_of_range(s);
      f = static_cast<U>(x);
    } catch (const std::exception&) {
      c.fail("expected an integer in [0, " + std::to_string(std::numeric_limits<U>::max()) + "], got '" + s + "'");
    }
    check(key, f, range);
  }
  void operator()(const char* key, bool& f) const {
    if (r.has(key)) f = r.child(key).as_bool();
  }
  void operator()(const char* key, std::string& f) const {
    if (r.has(key)) f = r.child(key).as_string();
  }
  void operator()(const char* key, std::vector<double>& f, const Range& range = any()) const {
    if (!r.has(key)) return;
    const yaml::Reader c = r.child(key);
    std::vector<double> v = c.as_doubles();
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!range.contains(v[i])) c.at(i).fail("must be " + range.describe() + ", got " + c.at(i).as_string());
    f = std::move(v);
  }
  void operator()(const char* key, std::vector<int>& f, const Range& range = any()) const {
    if (!r.has(key)) return;
    const yaml::Reader c = r.child(key);
    c.expect_sequence();
    std::vector<int> v;
    for (std::size_t i = 0; i < c.size(); ++i) {
      v.push_back(c.at(i).as_int());
      if (!range.contains(v.back())) c.at(i).fail("must be " + range.describe() + ", got " + c.at(i).as_string());
    }
    f = std::move(v);
  }
  template <class T, class = std::enable_if_t<kIsSection<T>>>
  void operator()(const char* key, T& section) const {
    if (r.has(key)) read_config(r.child(key), &section);
  }
  template <class T, class = std::enable_if_t<kIsSection<T>>>
  void operator()(const char* key, std::vector<T>& list) const {
    if (!r.has(key)) return;
    const yaml::Reader c = r.child(key);
    c.expect_sequence();
    std::vector<T> v(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) read_config(c.at(i), &v[i]);
    list = std::move(v);
  }
  template <class E>
  void choice(const char* key, E& e, std::initializer_list<const char*> names) const {
    if (!r.has(key)) return;
    const std::string s = r.child(key).as_string();
    int i = 0;
    std::string allowed;
    for (const char* n : names) {
      if (s == n) {
        e = static_cast<E>(i);
        return;
      }
      allowed += (allowed.empty() ? "" : "|") + std::string(n);
      ++i;
    }
    r.child(key).fail("expected one of " + allowed + ", got '" + s + "'");
  }
  void require(bool, const char*, const char*) const {}
};

// After reading: the constraints between fields, reported at the key when the file has it.
struct RequireChecker {
  const yaml::Reader& r;
  template <class T, class... R>
  void operator()(const char*, T&, R&&...) const {}
  template <class E>
  void choice(const char*, E&, std::initializer_list<const char*>) const {}
  void require(bool ok, const char* key, const char* what) const {
    if (ok) return;
    if (r.has(key)) r.child(key).fail(what);
    r.fail(std::string(key) + ": " + what);
  }
};

struct FieldWriter {
  ConfigWriter& w;
  template <class... R>
  void operator()(const char* key, const double& f, R&&...) const { w.value(key, format_double(f)); }
  template <class... R>
  void operator()(const char* key, const int& f, R&&...) const { w.value(key, std::to_string(f)); }
  template <class U, class... R, std::enable_if_t<kIsUnsigned<U>, int> = 0>
  void operator()(const char* key, const U& f, R&&...) const { w.value(key, std::to_string(f)); }
  void operator()(const char* key, const bool& f) const { w.value(key, f ? "true" : "false"); }
  void operator()(const char* key, const std::string& f) const { w.value(key, "\"" + f + "\""); }
  template <class T, class = std::enable_if_t<kIsSection<T>>>
  void operator()(const char* key, const std::vector<T>& list) const {
    if (list.empty()) {
      w.value(key, "[]");
      return;
    }
    w.begin_section(key);
    for (const T& item : list) {
      w.begin_item();
      write_config(w, item);
      w.end_item();
    }
    w.end_section();
  }
  template <class T, class... R, class = std::enable_if_t<!kIsSection<T>>>
  void operator()(const char* key, const std::vector<T>& f, R&&...) const {
    std::string s = "[";
    for (std::size_t i = 0; i < f.size(); ++i) {
      if constexpr (std::is_floating_point_v<T>) s += (i ? ", " : "") + format_double(f[i]);
      else s += (i ? ", " : "") + std::to_string(f[i]);
    }
    w.value(key, s + "]");
  }
  template <class T, class = std::enable_if_t<kIsSection<T>>>
  void operator()(const char* key, const T& section) const {
    w.begin_section(key);
    write_config(w, section);
    w.end_section();
  }
  template <class E>
  void choice(const char* key, const E& e, std::initializer_list<const char*> names) const {
    w.value(key, *(names.begin() + static_cast<int>(e)));
  }
  void require(bool, const char*, const char*) const {}
};

// The first field out of range, or constraint broken, as "key: what".
struct FieldValidator {
  std::string error;
  void fail(const std::string& key, const std::string& what) {
    if (error.empty()) error = key + ": " + what;
  }
  template <class T>
  void number(const char* key, T f, const Range& range) {
    if (!range.contains(static_cast<double>(f))) fail(key, "must be " + range.describe() + ", got " + format_double(static_cast<double>(f)));
  }
  void operator()(const char* key, const double& f, const Range& range = any()) { number(key, f, range); }
  void operator()(const char* key, const int& f, const Range& range = any()) { number(key, f, range); }
  template <class U, std::enable_if_t<kIsUnsigned<U>, int> = 0>
  void operator()(const char* key, const U& f, const Range& range = any()) { number(key, f, range); }
  void operator()(const char*, const bool&) {}
  void operator()(const char*, const std::string&) {}
  template <class T, class = std::enable_if_t<!kIsSection<T>>>
  void operator()(const char* key, const std::vector<T>& f, const Range& range = any()) {
    for (const T& x : f) number(key, x, range);
  }
  template <class T, class = std::enable_if_t<kIsSection<T>>, class = void>
  void operator()(const char* key, const std::vector<T>& list) {
    for (std::size_t i = 0; i < list.size(); ++i)
      if (Status s = list[i].validate(); !s) fail(std::string(key) + "[" + std::to_string(i) + "]", s.message());
  }
  template <class T, class = std::enable_if_t<kIsSection<T>>>
  void operator()(const char* key, const T& section) {
    if (Status s = section.validate(); !s) fail(key, s.message());
  }
  template <class E>
  void choice(const char*, const E&, std::initializer_list<const char*>) {}
  void require(bool ok, const char* key, const char* what) {
    if (!ok) fail(key, what);
  }
};

template <class C, class Visit>
void read_fields(const yaml::Reader& r, C* c, Visit visit) {
  if (r.node().IsNull()) return;  // an empty section: nothing changes
  KeyLister keys;
  visit(*c, keys);
  r.expect_keys(keys.keys);
  FieldReader reader{r};
  visit(*c, reader);
  RequireChecker checker{r};
  visit(*c, checker);
}

template <class C, class Visit>
void write_fields(ConfigWriter& w, const C& c, Visit visit) {
  FieldWriter writer{w};
  visit(c, writer);
}

template <class C, class Visit>
Status validate_fields(const C& c, Visit visit) {
  FieldValidator v;
  visit(c, v);
  return v.error.empty() ? Status::ok() : Status::invalid_argument(v.error);
}

// Reads a YAML file into *c (keys present override) and validates the result. Errors are
// usage errors naming the file, the line and the key.
template <class C>
Status read_config_file(const std::string& path, C* c) {
  auto text = read_text_file(path);
  if (!text) return Status(text.status().code(), "config: " + text.status().message());
  try {
    const yaml::Reader r = yaml::Reader::parse(*text, path);
    read_config(r, c);
  } catch (const yaml::ConfigError& e) {
    return Status::parse_error(e.what());
  }
  if (Status s = c->validate(); !s) return Status::invalid_argument(path + ": " + s.message());
  return Status::ok();
}

}  // namespace opo::config

// Defines read_config, write_config and T::validate from the field list VISIT (a function
// template visiting a T or a const T).
#define OPO_CONFIG_IO(T, VISIT)                                                                       \
  void read_config(const yaml::Reader& r, T* c) {                                                    \
    config::read_fields(r, c, [](auto& cc, auto& v) { VISIT(cc, v); });                             \
  }                                                                                                  \
  void write_config(ConfigWriter& w, const T& c) {                                                   \
    config::write_fields(w, c, [](auto& cc, auto& v) { VISIT(cc, v); });                            \
  }                                                                                                  \
  Status T::validate() const { return config::validate_fields(*this, [](auto& cc, auto& v) { VISIT(cc, v); }); }
