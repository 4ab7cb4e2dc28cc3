// The one strict YAML reader: every rule of yaml_reader.hpp, with the exact "FILE:LINE: key.path:
// message" it gives, for both walks (node-level Reader and the KeyReader cursor).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include "bftsmpc/common/yaml_reader.hpp"

using namespace bftsmpc;
using bftsmpc::yaml::KeyReader;
using bftsmpc::yaml::Reader;

namespace {

YAML::Node doc(const std::string& text) { return yaml::parse(text, "t.yaml").value(); }

std::vector<std::string> lines(const Status& st) {
  std::vector<std::string> out;
  if (st.ok()) return out;
  std::string m = st.error().message;
  std::size_t start = 0;
  while (start <= m.size()) {
    std::size_t end = m.find('\n', start);
    if (end == std::string::npos) end = m.size();
    out.push_back(m.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

bool has(const std::vector<std::string>& v, const std::string& line) {
  return std::find(v.begin(), v.end(), line) != v.end();
}

std::string dump(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& l : v) s += l + "\n";
  return s;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

TEST(YamlParse, MalformedYamlNamesFileAndLine) {
  auto r = yaml::parse("a: 1\nb: [unclosed\n", "bad.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message.rfind("bad.yaml:", 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find("malformed YAML"), std::string::npos) << r.error().message;
}

TEST(YamlParse, UnreadableFileNamesPathAndReason) {
  auto r = yaml::load_file("/nonexistent/x.yaml", "config file");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "/nonexistent/x.yaml: cannot read the config file: No such file or directory");
  const std::string p = ::testing::TempDir() + "/yaml_reader_ok.yaml";
  std::ofstream(p) << "a: 1\n";
  auto ok = yaml::load_file(p);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok.value()["a"].as<int>(), 1);
}

// --- Reader (node-level) ---------------------------------------------------------------------

TEST(YamlReader, MapReportsUnknownDuplicateAndMissingKeys) {
  YAML::Node n = doc("top:\n  a: 1\n  b: 2\n  a: 3\n  zz: 4\n");
  Reader r("t.yaml");
  EXPECT_TRUE(r.map(n, "", {"top"}));
  EXPECT_TRUE(r.map(n["top"], "top", {"a", "c"}, {"b"}));
  auto e = lines(r.status());
  EXPECT_TRUE(has(e, "t.yaml:4: top.a: duplicate key")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:5: top.zz: unknown key (valid keys here: a, c, b)")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:2: top.c: missing key")) << dump(e);  // the map's line
  EXPECT_EQ(e.size(), 3u) << dump(e);
}

TEST(YamlReader, NotAMapIsAnError) {
  Reader r("t.yaml");
  EXPECT_FALSE(r.map(doc("x: [1, 2]")["x"], "x", {"a"}));
  EXPECT_FALSE(r.map(doc("42"), "", {"a"}));
  auto e = lines(r.status());
  EXPECT_TRUE(has(e, "t.yaml:1: x: expected a map with keys a, got a list")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:1: expected a map with keys a, got '42'")) << dump(e);  // no empty path
}

TEST(YamlReader, NumbersRangesAndTypes) {
  YAML::Node n = doc("a: 5\nb: 1.5\nc: fast\nd: \"2\"\ne: .nan\nf: .inf\ng: 1\nh: [1]\n");
  Reader r("t.yaml");
  EXPECT_EQ(r.number(n, "m", "a", 0, 10), 5.0);
  EXPECT_EQ(r.number(n, "m", "b", 0, 1), 1.5);
  r.number(n, "m", "c", 0, 1);
  r.number(n, "m", "d", 0, 10);
  r.number(n, "m", "e", -kInf, kInf);
  r.number(n, "m", "f", 0, 1e9);
  EXPECT_EQ(r.number(n, "m", "f", 0, kInf), kInf);  // infinity only where the range is unbounded
  r.number(n, "m", "g", 1, 2, true);
  r.number(n, "m", "h", 0, 1);
  EXPECT_EQ(r.number(n, "m", "absent", 3, 4), 3.0);  // absent: no error here (map() reports it)
  auto e = lines(r.status());
  EXPECT_TRUE(has(e, "t.yaml:2: m.b: value 1.5 is out of range [0, 1]")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:3: m.c: expected a number, got 'fast'")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:4: m.d: expected a number, got the quoted string \"2\"")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:5: m.e: value .nan is not finite")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:6: m.f: value .inf is not finite")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:7: m.g: value 1 is out of range (1, 2]")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:8: m.h: expected a number, got a list")) << dump(e);
  EXPECT_EQ(e.size(), 7u) << dump(e);
}

TEST(YamlReader, IntegersBooleansStringsChoices) {
  YAML::Node n =
      doc("i: 7\nj: 1.5\nk: 300\nu: -1\nb: yes\nc: maybe\ns: ''\nt: {x: 1}\nch: green\ncq: blue\n");
  Reader r("t.yaml");
  EXPECT_EQ(r.integer(n, "", "i", 0, 10), 7);
  r.integer(n, "", "j", 0, 10);
  r.integer(n, "", "k", 0, 101);
  r.unsigned_integer(n, "", "u");
  EXPECT_TRUE(r.boolean(n, "", "b"));
  r.boolean(n, "", "c");
  r.string(n, "", "s");
  EXPECT_EQ(r.string(n, "", "s", true), "");
  r.string(n, "", "t");
  EXPECT_EQ(r.choice(n, "", "ch", {"red", "green"}), "green");
  EXPECT_EQ(r.choice(n, "", "cq", {"red", "green"}), "red");  // the first choice after an error
  auto e = lines(r.status());
  EXPECT_TRUE(has(e, "t.yaml:2: j: expected an integer, got '1.5'")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:3: k: value 300 is out of range [0, 101]")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:4: u: expected a non-negative integer, got '-1'")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:6: c: expected true or false, got 'maybe'")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:7: s: must not be empty")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:8: t: expected a string, got a map")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:10: cq: unknown value 'blue' (valid: red, green)")) << dump(e);
  EXPECT_EQ(e.size(), 7u) << dump(e);
}

// `key:` and `key: ~` are present keys with a wrong (null) value, reported at the key's line
// (yaml-cpp puts an empty value on the next line).
TEST(YamlReader, NullIsAWrongTypeAtTheKeysLine) {
  YAML::Node n = doc("a:\nb: ~\nc:\nd:\ne:\n");
  Reader r("t.yaml");
  r.number(n, "m", "a", 0, 1);
  r.integer(n, "m", "b", 0, 1);
  r.string(n, "m", "c");
  r.boolean(n, "m", "d");
  r.sequence(n, "m", "e", 0, 3, [](const YAML::Node&, const std::string&, std::size_t) {});
  auto e = lines(r.status());
  EXPECT_TRUE(has(e, "t.yaml:1: m.a: expected a number, got nothing (null)")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:2: m.b: expected an integer, got nothing (null)")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:3: m.c: expected a string, got nothing (null)")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:4: m.d: expected true or false, got nothing (null)")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:5: m.e: expected a list, got nothing (null)")) << dump(e);
  EXPECT_EQ(e.size(), 5u) << dump(e);
}

TEST(YamlReader, SequencesNameEveryItemByIndex) {
  YAML::Node n = doc("xs: [1, 2, x]\nys: [1]\n");
  Reader r("t.yaml");
  std::vector<double> got;
  r.sequence(n, "", "xs", 3, 3, [&](const YAML::Node& item, const std::string& p, std::size_t) {
    got.push_back(r.number_node(item, p, 0, 10));
  });
  r.sequence(n, "", "ys", 2, SIZE_MAX, [](const YAML::Node&, const std::string&, std::size_t) {});
  EXPECT_EQ(got.size(), 3u);
  auto e = lines(r.status());
  EXPECT_TRUE(has(e, "t.yaml:1: xs[2]: expected a number, got 'x'")) << dump(e);
  EXPECT_TRUE(has(e, "t.yaml:2: ys: list has 1 entries, expected 2 or more")) << dump(e);
  EXPECT_EQ(e.size(), 2u) << dump(e);
}

// --- KeyReader (cursor) ----------------------------------------------------------------------

TEST(KeyReader, ReadsNestedMapsWithFullPaths) {
  KeyReader r("t.yaml", doc("a:\n  b:\n    x: 1.5\n    n: 3\n    on: true\n    s: hi\n  y: 2\n"));
  r.push("a");
  r.push("b");
  EXPECT_EQ(r.path("x"), "a.b.x");
  EXPECT_EQ(r.number("x", 0, 2), 1.5);
  EXPECT_EQ(r.integer("n", 0, 5), 3);
  EXPECT_TRUE(r.boolean("on"));
  EXPECT_EQ(r.string("s", {"hi", "ho"}), "hi");
  r.pop();
  EXPECT_EQ(r.number("y", 0, 5), 2.0);
  r.pop();
  EXPECT_TRUE(r.finish().ok()) << r.finish().error().message;
}

TEST(KeyReader, ReportsEveryProblemAtOnceInWalkOrder) {
  const std::string text =
      "svc:\n"            // 1
      "  rate_hz: 300\n"  // 2  out of range
      "  mode: fast\n"    // 3  not a choice
      "  name:\n"         // 4  null
      "  rate_hz: 5\n"    // 5  duplicate
      "  colour: red\n"   // 6  unknown
      "other: 1\n";       // 7  unknown at the root
  KeyReader r("t.yaml", doc(text));
  r.push("svc");
  r.number("rate_hz", 1, 100);
  r.string("mode", {"slow", "lockstep"});
  r.string("name");
  r.boolean("enabled");  // missing
  r.pop();
  r.push("absent");  // missing map: no further errors from its keys
  r.number("x", 0, 1);
  r.pop();
  auto st = r.finish();
  auto e = lines(st);
  const std::vector<std::string> expected = {
      "t.yaml:5: svc.rate_hz: duplicate key",
      "t.yaml:2: svc.rate_hz: value 300 is out of range [1, 100]",
      "t.yaml:3: svc.mode: unknown value 'fast' (valid: slow, lockstep)",
      "t.yaml:4: svc.name: expected a string, got nothing (null)",
      "t.yaml:2: svc.enabled: missing key",
      "t.yaml:6: svc.colour: unknown key (valid keys here: rate_hz, mode, name, enabled)",
      "t.yaml:1: absent: missing key",
      "t.yaml:7: other: unknown key (valid keys here: svc, absent)",
  };
  EXPECT_EQ(e, expected) << dump(e);
}

TEST(KeyReader, PushOfANonMapAndOptionalKeys) {
  KeyReader r("t.yaml", doc("a: 3\nb:\nopt:\n  k: 2\n  q: x\n"));
  r.push("a");
  r.pop();
  r.push("b");
  r.pop();
  EXPECT_FALSE(r.push_optional("none"));
  ASSERT_TRUE(r.push_optional("opt"));
  EXPECT_EQ(r.optional_integer("k", 0, 5), 2);
  EXPECT_EQ(r.optional_integer("j", 0, 5), std::nullopt);  // absent: fine
  EXPECT_EQ(r.optional_number("z", 0, 5), std::nullopt);
  EXPECT_EQ(r.optional_boolean("z2"), std::nullopt);
  EXPECT_EQ(r.optional_string("q", {"x", "y"}), "x");
  r.pop();
  auto e = lines(r.finish());
  const std::vector<std::string> expected = {
      "t.yaml:1: a: expected a map, got '3'",
      "t.yaml:2: b: expected a map, got nothing (null)",
  };
  EXPECT_EQ(e, expected) << dump(e);
}

TEST(KeyReader, OptionalKeysAreStillCheckedAndKnown) {
  KeyReader r("t.yaml", doc("k: x\nn: ~\nwho: 1\n"));
  r.optional_integer("k", 0, 5);
  r.optional_number("n", 0, 5);
  r.optional_string("absent");
  auto e = lines(r.finish());
  const std::vector<std::string> expected = {
      "t.yaml:1: k: expected an integer, got 'x'",
      "t.yaml:2: n: expected a number, got nothing (null)",
      "t.yaml:3: who: unknown key (valid keys here: k, n, absent)",
  };
  EXPECT_EQ(e, expected) << dump(e);
}

TEST(KeyReader, TakeAndNodeLevelChecksShareOneErrorList) {
  KeyReader r("t.yaml", doc("list: [1, 2, 30]\ncross: 1\n"));
  YAML::Node list = r.take("list");
  r.reader().sequence_node(list, r.path("list"), 3, 3,
                           [&](const YAML::Node& item, const std::string& p, std::size_t) {
                             r.reader().number_node(item, p, 0, 10);
                           });
  r.number("cross", 0, 5);
  r.error("cross", "must be larger than list[0]");
  auto e = lines(r.finish());
  const std::vector<std::string> expected = {
      "t.yaml:1: list[2]: value 30 is out of range [0, 10]",
      "t.yaml:2: cross: must be larger than list[0]",
  };
  EXPECT_EQ(e, expected) << dump(e);
}

TEST(KeyReader, ARootThatIsNotAMapAndNonScalarKeys) {
  KeyReader a("t.yaml", doc("[1, 2]"));
  a.number("x", 0, 1);
  EXPECT_EQ(lines(a.finish()), std::vector<std::string>{"t.yaml:1: expected a map, got a list"});
  KeyReader b("t.yaml", doc("? [k]\n: 1\nx: 1\n"));
  b.number("x", 0, 1);
  auto e = lines(b.finish());
  EXPECT_EQ(e, std::vector<std::string>{"t.yaml:1: a key must be a plain name, got a list"}) << dump(e);
}

TEST(KeyReader, GarbageNeverThrows) {
  for (const char* text : {"", "~", "[]", "42", "a: {b: [1, {c: }]}", "a: [", "a: !!binary x", "? ? ?\n"}) {
    auto d = yaml::parse(text, "g.yaml");
    if (!d.ok()) continue;
    KeyReader r("g.yaml", d.value());
    r.push("a");
    r.push("b");
    r.number("c", 0, 1);
    r.string("d", {"x"});
    r.pop();
    r.optional_boolean("e");
    EXPECT_FALSE(r.finish().ok()) << text;
  }
}
