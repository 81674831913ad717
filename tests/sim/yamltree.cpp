#include "tests/sim/yamltree.hpp"

#include <yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace sim {

static YNode convert(yaml_document_t* doc, yaml_node_t* n, const std::string& file,
                     const std::string& path, int depth) {
  YNode y;
  y.file = file;
  y.path = path;
  y.line = (int)n->start_mark.line + 1;
  if (depth > 64) throw Error(file + ":" + std::to_string(y.line) + ": nesting too deep");
  switch (n->type) {
    case YAML_SCALAR_NODE: {
      y.scalar.assign((const char*)n->data.scalar.value, n->data.scalar.length);
      bool plain = n->data.scalar.style == YAML_PLAIN_SCALAR_STYLE;
      if (plain && (y.scalar.empty() || y.scalar == "~" || y.scalar == "null"))
        y.kind = YNode::Null;
      else
        y.kind = YNode::Scalar;
      break;
    }
    case YAML_SEQUENCE_NODE: {
      y.kind = YNode::Seq;
      int idx = 0;
      for (yaml_node_item_t* it = n->data.sequence.items.start; it < n->data.sequence.items.top; it++, idx++)
        y.items.push_back(convert(doc, yaml_document_get_node(doc, *it), file,
                                  path + "[" + std::to_string(idx) + "]", depth + 1));
      break;
    }
    case YAML_MAPPING_NODE: {
      y.kind = YNode::Map;
      for (yaml_node_pair_t* p = n->data.mapping.pairs.start; p < n->data.mapping.pairs.top; p++) {
        yaml_node_t* k = yaml_document_get_node(doc, p->key);
        if (k->type != YAML_SCALAR_NODE)
          throw Error(file + ":" + std::to_string(k->start_mark.line + 1) + ": mapping key must be a scalar");
        std::string key((const char*)k->data.scalar.value, k->data.scalar.length);
        for (auto& e : y.map)
          if (e.first == key)
            throw Error(file + ":" + std::to_string(k->start_mark.line + 1) + ": duplicate key '" +
                        (path.empty() ? key : path + "." + key) + "'");
        y.map.emplace_back(key, convert(doc, yaml_document_get_node(doc, p->value), file,
                                        path.empty() ? key : path + "." + key, depth + 1));
      }
      break;
    }
    default: y.kind = YNode::Null;
  }
  return y;
}

YNode YNode::load(const std::string& file) {
  FILE* f = fopen(file.c_str(), "rb");
  if (!f) throw Error(file + ": cannot open: " + strerror(errno));
  yaml_parser_t parser;
  yaml_document_t doc;
  yaml_parser_initialize(&parser);
  yaml_parser_set_input_file(&parser, f);
  if (!yaml_parser_load(&parser, &doc)) {
    std::string msg = file + ":" + std::to_string(parser.problem_mark.line + 1) + ": YAML syntax error: " +
                      (parser.problem ? parser.problem : "unknown");
    yaml_parser_delete(&parser);
    fclose(f);
    throw Error(msg);
  }
  YNode root;
  root.file = file;
  yaml_node_t* r = yaml_document_get_root_node(&doc);
  try {
    if (r) root = convert(&doc, r, file, "", 0);
  } catch (...) {
    yaml_document_delete(&doc);
    yaml_parser_delete(&parser);
    fclose(f);
    throw;
  }
  yaml_document_delete(&doc);
  yaml_parser_delete(&parser);
  fclose(f);
  return root;
}

std::string YNode::where() const { return file + ":" + std::to_string(line); }

void YNode::reject(const std::string& expected) const {
  std::string got;
  switch (kind) {
    case Null: got = "nothing"; break;
    case Scalar: got = "'" + scalar + "'"; break;
    case Seq: got = "a list"; break;
    case Map: got = "a mapping"; break;
  }
  throw Error(where() + ": key '" + path + "': expected " + expected + ", got " + got);
}

const YNode* YNode::get(const std::string& key) const {
  if (kind != Map) return nullptr;
  for (auto& e : map)
    if (e.first == key) return &e.second;
  return nullptr;
}

const YNode& YNode::at(const std::string& key) const {
  if (kind != Map) reject("a mapping with key '" + key + "'");
  const YNode* n = get(key);
  if (!n) throw Error(where() + ": key '" + (path.empty() ? key : path + "." + key) + "': missing");
  return *n;
}

double YNode::num() const {
  if (kind != Scalar) reject("a number");
  char* end = nullptr;
  errno = 0;
  double v = strtod(scalar.c_str(), &end);
  if (end == scalar.c_str() || *end || errno || !std::isfinite(v)) reject("a finite number");
  return v;
}

long YNode::integer() const {
  if (kind != Scalar) reject("an integer");
  char* end = nullptr;
  errno = 0;
  long v = strtol(scalar.c_str(), &end, 0);
  if (end == scalar.c_str() || *end || errno) reject("an integer");
  return v;
}

bool YNode::boolean() const {
  if (kind == Scalar) {
    if (scalar == "true" || scalar == "yes" || scalar == "on") return true;
    if (scalar == "false" || scalar == "no" || scalar == "off") return false;
  }
  reject("true or false");
}

const std::string& YNode::str() const {
  if (kind != Scalar) reject("a string");
  return scalar;
}

std::vector<double> YNode::nums(size_t n) const {
  if (kind != Seq || (n && items.size() != n))
    reject(n ? "a list of " + std::to_string(n) + " numbers" : "a list of numbers");
  std::vector<double> v;
  for (auto& i : items) v.push_back(i.num());
  return v;
}

void YNode::only(const std::vector<std::string>& allowed) const {
  if (kind != Map) reject("a mapping");
  for (auto& e : map) {
    bool ok = false;
    for (auto& a : allowed) ok |= a == e.first;
    if (!ok) {
      std::string list;
      for (auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw Error(e.second.where() + ": key '" + e.second.path + "': unknown key (expected one of: " + list + ")");
    }
  }
}

double YNode::num_or(const std::string& key, double dflt) const {
  const YNode* n = get(key);
  return n ? n->num() : dflt;
}

std::string YNode::str_or(const std::string& key, const std::string& dflt) const {
  const YNode* n = get(key);
  return n ? n->str() : dflt;
}

}  // namespace sim
