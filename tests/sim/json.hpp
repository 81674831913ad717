// Minimal JSON writing helpers for the simulator's outputs.
#pragma once
#include <cstdio>
#include <string>

#include "tests/sim/model.hpp"

namespace sim {

inline void jnum(std::string& s, double v) {
  char b[32];
  snprintf(b, sizeof b, "%.10g", v);
  s += b;
}

template <class V>
inline void jarr(std::string& s, const V& v, int n) {
  s += '[';
  for (int i = 0; i < n; i++) {
    if (i) s += ',';
    jnum(s, v[i]);
  }
  s += ']';
}

inline void jstr(std::string& s, const std::string& v) {
  s += '"';
  for (char c : v) {
    if (c == '"' || c == '\\') s += '\\';
    s += c;
  }
  s += '"';
}

}  // namespace sim
