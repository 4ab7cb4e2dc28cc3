#pragma once
// The project's one strict YAML reader (house style "Config is strict"): the scenario loader, the
// service configs and the planner settings all read through it, so they share one set of rules:
//  - unknown keys, duplicate keys and missing required keys are errors;
//  - a present key with an empty or `~` value is a wrong type ("got nothing (null)"), not missing;
//  - numbers, integers and booleans must be plain scalars: a quoted "5" is a string, not a number;
//  - NaN is never a number; +-infinity only where the accepted range itself is unbounded;
//  - every problem is collected, none stops the walk, and all are reported at once, one per line,
//    as "FILE:LINE: key.path: message" (LINE is "?" when the document has no position for it).
//
// Two ways to walk a document, with the same checks and messages:
//  - Reader: node-level checks with explicit key paths, for formats with lists of maps (the
//    scenario format): map(node, path, required, optional) checks a map's keys at once.
//  - KeyReader: a cursor over nested maps for flat config files: push("block"), read keys by
//    name, pop(); the keys nobody read are reported as unknown when their map is popped.
//
// Thread-safety: a Reader / KeyReader is a single-threaded builder; YAML nodes are not shared.

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"

namespace bftsmpc::yaml {

/// Parses YAML text. Errors: malformed YAML, as "FILE_NAME:LINE: malformed YAML: <parser message>".
Result<YAML::Node> parse(const std::string& text, const std::string& file_name);

/// Reads and parses a file. Errors: the file cannot be read ("PATH: cannot read the <what>: <reason>"),
/// malformed YAML (as parse()). `what` names the file for the user, e.g. "config file".
Result<YAML::Node> load_file(const std::string& path, const std::string& what = "YAML file");

/// "a.b" from ("a", "b"); "b" from ("", "b").
std::string join_path(const std::string& path, const std::string& key);

/// How a node reads in a message: "'text'" for a scalar, "a map", "a list", "nothing (null)".
std::string describe(const YAML::Node& node);

/// Collects errors while walking a document. Every accessor records an error and returns a
/// neutral value (the range's lower end, false, "", the first choice) when the value is unusable,
/// so that the walk continues and reports everything. Accessors that take (parent, key) return
/// that neutral value silently when the key is absent: map() reports a missing key.
class Reader {
 public:
  explicit Reader(std::string file_name);

  const std::string& file_name() const { return file_; }

  /// The value of `key` in `parent`: Undefined when absent or `parent` is not a map; the first one
  /// of duplicates (map() reports the others). If `at` is given it receives the node whose line
  /// names the value in a message: the value, or the key when the value is empty (`key:`), since
  /// yaml-cpp gives an empty value the position of the next token.
  static YAML::Node value(const YAML::Node& parent, const std::string& key, YAML::Node* at = nullptr);

  /// Records "FILE:LINE: path: message" with LINE taken from `at` (the path is left out if empty).
  void error(const YAML::Node& at, const std::string& path, const std::string& message);
  const std::vector<std::string>& errors() const { return errors_; }
  bool ok() const { return errors_.empty(); }
  /// Ok, or one Error with every message recorded so far, one per line, in document-walk order.
  Status status() const;

  /// Checks that `node` is a map whose keys are `required` plus any of `optional`: reports a
  /// non-map (false is returned then), every duplicate key, every unknown key (listing the valid
  /// ones) and every missing required key (at the map's line).
  bool map(const YAML::Node& node, const std::string& path, const std::vector<std::string>& required,
           const std::vector<std::string>& optional = {});
  /// As map(), for keys that are not known in advance: reports a non-map and duplicate keys only.
  bool map_no_key_check(const YAML::Node& node, const std::string& path);

  /// Number in [lo, hi] (an end is excluded when its *_open flag is set). Errors: not a plain
  /// scalar number, NaN, an infinity outside the range, a value outside the range.
  double number(const YAML::Node& parent, const std::string& path, const std::string& key, double lo,
                double hi, bool lo_open = false, bool hi_open = false);
  double number_node(const YAML::Node& node, const std::string& path, double lo, double hi,
                     bool lo_open = false, bool hi_open = false);
  /// Integer in [lo, hi]. Errors: not a plain scalar integer ("1.5", "x"), a value outside the range.
  std::int64_t integer(const YAML::Node& parent, const std::string& path, const std::string& key,
                       std::int64_t lo, std::int64_t hi);
  std::int64_t integer_node(const YAML::Node& node, const std::string& path, std::int64_t lo,
                            std::int64_t hi);
  /// Integer >= 0 up to 2^64 - 1. Errors: not a plain scalar non-negative integer.
  std::uint64_t unsigned_integer(const YAML::Node& parent, const std::string& path, const std::string& key);
  /// true / false (YAML 1.2 core spellings and yaml-cpp's yes/no/on/off). Errors: anything else.
  bool boolean(const YAML::Node& parent, const std::string& path, const std::string& key);
  bool boolean_node(const YAML::Node& node, const std::string& path);
  /// A scalar as text. Errors: not a scalar; empty unless allow_empty.
  std::string string(const YAML::Node& parent, const std::string& path, const std::string& key,
                     bool allow_empty = false);
  std::string string_node(const YAML::Node& node, const std::string& path, bool allow_empty = false);
  /// One of `options` (non-empty). Errors: as string(), "unknown value 'x' (valid: a, b)". Returns
  /// options.front() on any error.
  std::string choice(const YAML::Node& parent, const std::string& path, const std::string& key,
                     const std::vector<std::string>& options);
  std::string choice_node(const YAML::Node& node, const std::string& path,
                          const std::vector<std::string>& options);
  /// A list of min_size..max_size entries (SIZE_MAX: no upper limit); calls each(item, "path[i]", i)
  /// for every entry, also when the size is wrong. Errors: not a list, a wrong size.
  using ItemFn = std::function<void(const YAML::Node&, const std::string&, std::size_t)>;
  void sequence(const YAML::Node& parent, const std::string& path, const std::string& key,
                std::size_t min_size, std::size_t max_size, const ItemFn& each);
  void sequence_node(const YAML::Node& node, const std::string& path, std::size_t min_size,
                     std::size_t max_size, const ItemFn& each);

 private:
  std::string file_;
  std::vector<std::string> errors_;
};

/// A cursor over nested maps (the service configs): keys are read by name from the current map,
/// push() descends, pop() ascends and reports the keys of the popped map that nobody read as
/// unknown (listing the ones that were read), finish() pops everything and returns every error.
/// Required accessors report a missing key at the map's line; the optional_* accessors accept an
/// absent key (std::nullopt) but check a present one exactly as the required ones do. A key is
/// "known" once any accessor asked for it, present or not.
class KeyReader {
 public:
  /// `root` should be a map (else an error is recorded); errors name `file_name`.
  KeyReader(std::string file_name, YAML::Node root);

  /// Descends into the map `key` (an error if missing or not a map; the reader then stays at an
  /// empty placeholder where reads return neutral values and add no further errors).
  void push(const std::string& key);
  /// As push() if `key` is present (returns true); false and no descent if it is absent.
  bool push_optional(const std::string& key);
  /// Ascends; pop() at the root does nothing.
  void pop();

  /// Required number in [lo, hi] (ends excluded with the *_open flags).
  double number(const std::string& key, double lo, double hi, bool lo_open = false, bool hi_open = false);
  /// Required integer in [lo, hi].
  std::int64_t integer(const std::string& key, std::int64_t lo, std::int64_t hi);
  bool boolean(const std::string& key);
  /// Required non-empty string; if `choices` is non-empty it must be one of them.
  std::string string(const std::string& key, const std::vector<std::string>& choices = {});

  std::optional<double> optional_number(const std::string& key, double lo, double hi, bool lo_open = false,
                                        bool hi_open = false);
  std::optional<std::int64_t> optional_integer(const std::string& key, std::int64_t lo, std::int64_t hi);
  std::optional<bool> optional_boolean(const std::string& key);
  std::optional<std::string> optional_string(const std::string& key,
                                             const std::vector<std::string>& choices = {});

  /// The value of `key` in the current map, marked as known (Undefined when absent), for reading
  /// lists and other shapes with reader()'s node-level checks at path(key).
  YAML::Node take(const std::string& key);
  /// "a.b.key" for `key` in the current map.
  std::string path(const std::string& key) const;
  /// "a.b", the path of the current map ("" at the root).
  const std::string& path() const { return stack_.back().path; }
  /// False after a failed push() (or a root that is not a map): the current map is a placeholder.
  bool at_map() const { return stack_.back().valid; }
  /// The current map (an empty map after a failed push()).
  const YAML::Node& node() const { return stack_.back().node; }
  /// The underlying error sink (shared with the node-level checks).
  Reader& reader() { return reader_; }

  /// Records "FILE:LINE: path.key: message" at `key`'s line, or the current map's if `key` is absent
  /// (e.g. a cross-key check).
  void error(const std::string& key, const std::string& message);

  /// Pops every map (reporting unknown keys) and returns Ok or every error, one per line.
  Status finish();

 private:
  struct Frame {
    YAML::Node node;
    std::string path;
    std::vector<std::string> known;
    bool valid = true;
  };
  YAML::Node child(const std::string& key, bool required);
  void check_unknown(const Frame& frame);

  Reader reader_;
  std::vector<Frame> stack_;
};

}  // namespace bftsmpc::yaml
