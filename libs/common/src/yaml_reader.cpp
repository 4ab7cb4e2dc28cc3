#include "bftsmpc/common/yaml_reader.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

namespace bftsmpc::yaml {

namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string join(const std::vector<std::string>& items) {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) s += (i ? ", " : "") + items[i];
  return s;
}

// Note: YAML::Node's operator= writes through to the node it refers to (it would edit the document);
// this file rebinds handles with Node::reset() only.

// yaml-cpp tags a quoted scalar "!" (non-specific tag): such a value is a string, whatever it spells.
bool quoted(const YAML::Node& n) { return n.Tag() == "!"; }

std::string range_text(double lo, double hi, bool lo_open, bool hi_open) {
  return std::string(lo_open ? "(" : "[") + fmt(lo) + ", " + fmt(hi) + (hi_open ? ")" : "]");
}

}  // namespace

Result<YAML::Node> parse(const std::string& text, const std::string& file_name) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    const std::string line = e.mark.line >= 0 ? std::to_string(e.mark.line + 1) : std::string("?");
    return make_error(file_name + ":" + line + ": malformed YAML: " + e.msg);
  }
}

Result<YAML::Node> load_file(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) return make_error(path + ": cannot read the " + what + ": " + std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

std::string join_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Scalar:
      return quoted(n) ? "the quoted string \"" + n.Scalar() + "\"" : "'" + n.Scalar() + "'";
    case YAML::NodeType::Null:
      return "nothing (null)";
    default:
      return "an undefined value";
  }
}

// ---------------------------------------------------------------------------------------------
// Reader

Reader::Reader(std::string file_name) : file_(std::move(file_name)) {}

void Reader::error(const YAML::Node& at, const std::string& path, const std::string& message) {
  const int line = at.IsDefined() ? at.Mark().line + 1 : 0;
  std::string e = file_ + ":" + (line > 0 ? std::to_string(line) : std::string("?")) + ": ";
  if (!path.empty()) e += path + ": ";
  errors_.push_back(e + message);
}

Status Reader::status() const {
  if (errors_.empty()) return Ok{};
  std::string all;
  for (const auto& e : errors_) all += (all.empty() ? "" : "\n") + e;
  return make_error(all);
}

YAML::Node Reader::value(const YAML::Node& parent, const std::string& key, YAML::Node* at) {
  if (!parent.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  for (auto it = parent.begin(); it != parent.end(); ++it) {
    if (it->first.IsScalar() && it->first.Scalar() == key) {
      if (at) at->reset(it->second.IsNull() ? it->first : it->second);
      return it->second;  // the first of duplicates (map() reports the others)
    }
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

bool Reader::map_no_key_check(const YAML::Node& n, const std::string& path) {
  if (!n.IsMap()) {
    error(n, path, "expected a map, got " + describe(n));
    return false;
  }
  std::set<std::string> seen;
  for (auto it = n.begin(); it != n.end(); ++it) {
    if (!it->first.IsScalar()) {
      error(it->first, path, "a key must be a plain name, got " + describe(it->first));
      continue;
    }
    const std::string k = it->first.Scalar();
    if (!seen.insert(k).second) error(it->first, join_path(path, k), "duplicate key");
  }
  return true;
}

bool Reader::map(const YAML::Node& n, const std::string& path, const std::vector<std::string>& required,
                 const std::vector<std::string>& optional) {
  if (!n.IsMap()) {
    error(n, path, "expected a map with keys " + join(required) + ", got " + describe(n));
    return false;
  }
  std::vector<std::string> valid = required;
  valid.insert(valid.end(), optional.begin(), optional.end());
  std::set<std::string> seen;
  for (auto it = n.begin(); it != n.end(); ++it) {
    if (!it->first.IsScalar()) {
      error(it->first, path, "a key must be a plain name, got " + describe(it->first));
      continue;
    }
    const std::string k = it->first.Scalar();
    if (!seen.insert(k).second) error(it->first, join_path(path, k), "duplicate key");
    if (std::find(valid.begin(), valid.end(), k) == valid.end())
      error(it->first, join_path(path, k), "unknown key (valid keys here: " + join(valid) + ")");
  }
  for (const auto& k : required)
    if (!seen.count(k)) error(n, join_path(path, k), "missing key");
  return true;
}

double Reader::number(const YAML::Node& parent, const std::string& path, const std::string& key, double lo,
                      double hi, bool lo_open, bool hi_open) {
  YAML::Node at;
  YAML::Node n = value(parent, key, &at);
  if (!n.IsDefined()) return lo;
  if (n.IsNull()) {
    error(at, join_path(path, key), "expected a number, got " + describe(n));
    return lo;
  }
  return number_node(n, join_path(path, key), lo, hi, lo_open, hi_open);
}

double Reader::number_node(const YAML::Node& n, const std::string& p, double lo, double hi, bool lo_open,
                           bool hi_open) {
  double v = 0.0;
  if (!n.IsScalar() || quoted(n) || !YAML::convert<double>::decode(n, v)) {
    error(n, p, "expected a number, got " + describe(n));
    return lo;
  }
  // Infinity is a value only where the range is unbounded on that side; NaN never is.
  const bool infinity_allowed = (std::isinf(v) && v > 0 && std::isinf(hi) && hi > 0 && !hi_open) ||
                                (std::isinf(v) && v < 0 && std::isinf(lo) && lo < 0 && !lo_open);
  if (!std::isfinite(v) && !infinity_allowed) {
    error(n, p, "value " + n.Scalar() + " is not finite");
    return lo;
  }
  const bool below = lo_open ? v <= lo : v < lo;
  const bool above = hi_open ? v >= hi : v > hi;
  if (below || above)
    error(n, p, "value " + fmt(v) + " is out of range " + range_text(lo, hi, lo_open, hi_open));
  return v;
}

std::int64_t Reader::integer(const YAML::Node& parent, const std::string& path, const std::string& key,
                             std::int64_t lo, std::int64_t hi) {
  YAML::Node at;
  YAML::Node n = value(parent, key, &at);
  if (!n.IsDefined()) return lo;
  if (n.IsNull()) {
    error(at, join_path(path, key), "expected an integer, got " + describe(n));
    return lo;
  }
  return integer_node(n, join_path(path, key), lo, hi);
}

std::int64_t Reader::integer_node(const YAML::Node& n, const std::string& p, std::int64_t lo,
                                  std::int64_t hi) {
  long long v = 0;
  if (!n.IsScalar() || quoted(n) || !YAML::convert<long long>::decode(n, v)) {
    error(n, p, "expected an integer, got " + describe(n));
    return lo;
  }
  if (v < lo || v > hi)
    error(n, p,
          "value " + std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " +
              std::to_string(hi) + "]");
  return v;
}

std::uint64_t Reader::unsigned_integer(const YAML::Node& parent, const std::string& path,
                                       const std::string& key) {
  YAML::Node at;
  YAML::Node n = value(parent, key, &at);
  if (!n.IsDefined()) return 0;
  unsigned long long v = 0;
  if (!n.IsScalar() || quoted(n) || n.Scalar().empty() || n.Scalar()[0] == '-' ||
      !YAML::convert<unsigned long long>::decode(n, v)) {
    error(at, join_path(path, key), "expected a non-negative integer, got " + describe(n));
    return 0;
  }
  return v;
}

bool Reader::boolean(const YAML::Node& parent, const std::string& path, const std::string& key) {
  YAML::Node at;
  YAML::Node n = value(parent, key, &at);
  if (!n.IsDefined()) return false;
  if (n.IsNull()) {
    error(at, join_path(path, key), "expected true or false, got " + describe(n));
    return false;
  }
  return boolean_node(n, join_path(path, key));
}

bool Reader::boolean_node(const YAML::Node& n, const std::string& p) {
  bool v = false;
  if (!n.IsScalar() || quoted(n) || !YAML::convert<bool>::decode(n, v)) {
    error(n, p, "expected true or false, got " + describe(n));
    return false;
  }
  return v;
}

std::string Reader::string(const YAML::Node& parent, const std::string& path, const std::string& key,
                           bool allow_empty) {
  YAML::Node at;
  YAML::Node n = value(parent, key, &at);
  if (!n.IsDefined()) return {};
  if (n.IsNull()) {
    error(at, join_path(path, key), "expected a string, got " + describe(n));
    return {};
  }
  return string_node(n, join_path(path, key), allow_empty);
}

std::string Reader::string_node(const YAML::Node& n, const std::string& p, bool allow_empty) {
  if (!n.IsScalar()) {
    error(n, p, "expected a string, got " + describe(n));
    return {};
  }
  if (!allow_empty && n.Scalar().empty()) error(n, p, "must not be empty");
  return n.Scalar();
}

std::string Reader::choice(const YAML::Node& parent, const std::string& path, const std::string& key,
                           const std::vector<std::string>& options) {
  YAML::Node at;
  YAML::Node n = value(parent, key, &at);
  if (!n.IsDefined()) return options.front();
  if (n.IsNull()) {
    error(at, join_path(path, key), "expected a string, got " + describe(n));
    return options.front();
  }
  return choice_node(n, join_path(path, key), options);
}

std::string Reader::choice_node(const YAML::Node& n, const std::string& p,
                                const std::vector<std::string>& options) {
  if (!n.IsScalar()) {
    error(n, p, "expected a string, got " + describe(n));
    return options.front();
  }
  const std::string s = n.Scalar();
  if (std::find(options.begin(), options.end(), s) == options.end()) {
    error(n, p, "unknown value '" + s + "' (valid: " + join(options) + ")");
    return options.front();
  }
  return s;
}

void Reader::sequence(const YAML::Node& parent, const std::string& path, const std::string& key,
                      std::size_t min_size, std::size_t max_size, const ItemFn& each) {
  YAML::Node at;
  YAML::Node n = value(parent, key, &at);
  if (!n.IsDefined()) return;
  if (n.IsNull()) {
    error(at, join_path(path, key), "expected a list, got " + describe(n));
    return;
  }
  sequence_node(n, join_path(path, key), min_size, max_size, each);
}

void Reader::sequence_node(const YAML::Node& n, const std::string& p, std::size_t min_size,
                           std::size_t max_size, const ItemFn& each) {
  if (!n.IsSequence()) {
    error(n, p, "expected a list, got " + describe(n));
    return;
  }
  if (n.size() < min_size || n.size() > max_size) {
    std::string expected = std::to_string(min_size);
    if (max_size == SIZE_MAX)
      expected += " or more";
    else if (max_size != min_size)
      expected += " to " + std::to_string(max_size);
    error(n, p, "list has " + std::to_string(n.size()) + " entries, expected " + expected);
  }
  for (std::size_t i = 0; i < n.size(); ++i) each(n[i], p + "[" + std::to_string(i) + "]", i);
}

// ---------------------------------------------------------------------------------------------
// KeyReader

KeyReader::KeyReader(std::string file_name, YAML::Node root) : reader_(std::move(file_name)) {
  const bool valid = reader_.map_no_key_check(root, "");
  stack_.push_back({valid ? root : YAML::Node(YAML::NodeType::Map), "", {}, valid});
}

std::string KeyReader::path(const std::string& key) const { return join_path(stack_.back().path, key); }

YAML::Node KeyReader::child(const std::string& key, bool required) {
  Frame& f = stack_.back();
  if (std::find(f.known.begin(), f.known.end(), key) == f.known.end()) f.known.push_back(key);
  if (!f.valid) return YAML::Node(YAML::NodeType::Undefined);
  for (auto it = f.node.begin(); it != f.node.end(); ++it)
    if (it->first.IsScalar() && it->first.Scalar() == key) return it->second;
  if (required) reader_.error(f.node, path(key), "missing key");
  return YAML::Node(YAML::NodeType::Undefined);
}

YAML::Node KeyReader::take(const std::string& key) { return child(key, false); }

void KeyReader::push(const std::string& key) {
  YAML::Node n = child(key, true);
  const std::string p = path(key);
  bool valid = false;
  if (n.IsDefined()) {
    if (n.IsNull()) {
      YAML::Node at;
      Reader::value(stack_.back().node, key, &at);
      reader_.error(at, p, "expected a map, got " + describe(n));
    } else {
      valid = reader_.map_no_key_check(n, p);
    }
  }
  stack_.push_back({valid ? n : YAML::Node(YAML::NodeType::Map), p, {}, valid});
}

bool KeyReader::push_optional(const std::string& key) {
  if (!take(key).IsDefined()) return false;
  push(key);
  return true;
}

void KeyReader::check_unknown(const Frame& f) {
  if (!f.valid) return;
  for (auto it = f.node.begin(); it != f.node.end(); ++it) {
    if (!it->first.IsScalar()) continue;  // reported when the map was entered
    const std::string k = it->first.Scalar();
    if (std::find(f.known.begin(), f.known.end(), k) == f.known.end())
      reader_.error(it->first, join_path(f.path, k), "unknown key (valid keys here: " + join(f.known) + ")");
  }
}

void KeyReader::pop() {
  if (stack_.size() <= 1) return;
  check_unknown(stack_.back());
  stack_.pop_back();
}

Status KeyReader::finish() {
  while (stack_.size() > 1) pop();
  check_unknown(stack_.front());
  stack_.front().known.clear();
  stack_.front().valid = false;  // a second finish() reports nothing twice
  return reader_.status();
}

void KeyReader::error(const std::string& key, const std::string& message) {
  YAML::Node at;
  for (auto it = stack_.back().node.begin(); it != stack_.back().node.end(); ++it)
    if (it->first.IsScalar() && it->first.Scalar() == key) {
      at.reset(it->first);
      break;
    }
  if (!at.IsDefined() || at.IsNull()) at.reset(stack_.back().node);
  reader_.error(at, path(key), message);
}

double KeyReader::number(const std::string& key, double lo, double hi, bool lo_open, bool hi_open) {
  if (!child(key, true).IsDefined()) return lo;
  return reader_.number(node(), stack_.back().path, key, lo, hi, lo_open, hi_open);
}

std::int64_t KeyReader::integer(const std::string& key, std::int64_t lo, std::int64_t hi) {
  if (!child(key, true).IsDefined()) return lo;
  return reader_.integer(node(), stack_.back().path, key, lo, hi);
}

bool KeyReader::boolean(const std::string& key) {
  if (!child(key, true).IsDefined()) return false;
  return reader_.boolean(node(), stack_.back().path, key);
}

std::string KeyReader::string(const std::string& key, const std::vector<std::string>& choices) {
  if (!child(key, true).IsDefined()) return choices.empty() ? std::string() : choices.front();
  if (choices.empty()) return reader_.string(node(), stack_.back().path, key);
  return reader_.choice(node(), stack_.back().path, key, choices);
}

std::optional<double> KeyReader::optional_number(const std::string& key, double lo, double hi, bool lo_open,
                                                 bool hi_open) {
  if (!child(key, false).IsDefined()) return std::nullopt;
  return reader_.number(node(), stack_.back().path, key, lo, hi, lo_open, hi_open);
}

std::optional<std::int64_t> KeyReader::optional_integer(const std::string& key, std::int64_t lo,
                                                        std::int64_t hi) {
  if (!child(key, false).IsDefined()) return std::nullopt;
  return reader_.integer(node(), stack_.back().path, key, lo, hi);
}

std::optional<bool> KeyReader::optional_boolean(const std::string& key) {
  if (!child(key, false).IsDefined()) return std::nullopt;
  return reader_.boolean(node(), stack_.back().path, key);
}

std::optional<std::string> KeyReader::optional_string(const std::string& key,
                                                      const std::vector<std::string>& choices) {
  if (!child(key, false).IsDefined()) return std::nullopt;
  if (choices.empty()) return reader_.string(node(), stack_.back().path, key);
  return reader_.choice(node(), stack_.back().path, key, choices);
}

}  // namespace bftsmpc::yaml
