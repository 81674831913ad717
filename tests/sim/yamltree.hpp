// A small YAML document tree (libyaml's document API) with line numbers, so
// scenario and rig errors can say FILE:LINE: key 'a.b': expected ..., got ....
#pragma once
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "tests/sim/model.hpp"

namespace sim {

struct YNode {
  enum Kind { Null, Scalar, Seq, Map } kind = Null;
  std::string scalar;
  std::vector<YNode> items;                         // Seq
  std::vector<std::pair<std::string, YNode>> map;   // Map (document order)
  int line = 0;                                     // 1-based
  std::string file;
  std::string path;                                 // dotted key path, for messages

  // Loads FILE; throws Error "FILE:LINE: ..." on syntax errors.
  static YNode load(const std::string& file);

  const YNode* get(const std::string& key) const;   // nullptr if absent (Map only)
  bool has(const std::string& key) const { return get(key) != nullptr; }
  // Throws unless the key exists.
  const YNode& at(const std::string& key) const;
  // Typed accessors; throw "FILE:LINE: key 'path': expected ..., got ..." on mismatch.
  double num() const;
  long integer() const;
  bool boolean() const;
  const std::string& str() const;
  std::vector<double> nums(size_t n = 0) const;     // n = 0: any length
  // Rejects keys not in `allowed`.
  void only(const std::vector<std::string>& allowed) const;
  [[noreturn]] void reject(const std::string& expected) const;
  std::string where() const;

  double num_or(const std::string& key, double dflt) const;
  std::string str_or(const std::string& key, const std::string& dflt) const;
};

}  // namespace sim
