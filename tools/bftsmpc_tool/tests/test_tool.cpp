// Pipes requests through the real bftsmpc-tool binary and checks every response line.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

using nlohmann::json;

namespace {

#ifndef BFTSMPC_TOOL_PATH
#error "BFTSMPC_TOOL_PATH must point at the bftsmpc-tool binary"
#endif

struct Run {
  std::vector<std::string> lines;
  int status = -1;
};

// Writes `input` to a private file and runs the tool with it on stdin.
Run run_tool(const std::string& input, const std::string& args = "") {
  const auto dir = std::filesystem::temp_directory_path();
  const auto path = dir / ("bftsmpc_tool_test_" + std::to_string(::getpid()) + "_" +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".jsonl");
  {
    std::ofstream out(path);
    out << input;
  }
  const std::string cmd = std::string("'") + BFTSMPC_TOOL_PATH + "' " + args + " < '" + path.string() + "'";
  Run r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    ADD_FAILURE() << "popen failed: " << cmd;
    return r;
  }
  std::string cur;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) cur.append(buf, n);
  r.status = ::pclose(p);
  std::filesystem::remove(path);
  size_t start = 0;
  while (start < cur.size()) {
    size_t end = cur.find('\n', start);
    if (end == std::string::npos) end = cur.size();
    r.lines.push_back(cur.substr(start, end - start));
    start = end + 1;
  }
  return r;
}

const std::string kPaperMasses =
    R"("frame":["keep","change"],"masses":[{"set":["keep"],"m":0.4},{"set":["change"],"m":0.1},{"set":["keep","change"],"m":0.5}])";

}  // namespace

TEST(BftsmpcTool, PaperExamplesExactly) {
  const std::string in = R"({"op":"transform","method":"inverse_plausibility",)" + kPaperMasses + "}\n" +
                         R"({"op":"bel",)" + kPaperMasses + R"(,"set":["keep"]})" + "\n" + R"({"op":"pl",)" +
                         kPaperMasses + R"(,"set":["keep"]})" + "\n" +
                         R"({"op":"tightening","gamma":0.5,"alpha":0.2,"mu":0.5,"pl":0.9})" + "\n" +
                         R"({"op":"tightening","gamma":0.5,"alpha":0.2,"mu":0,"pl":0.1})" + "\n" +
                         R"({"op":"transform","method":"normalized_singletons",)" + kPaperMasses + "}\n" +
                         R"({"op":"transform","method":"pignistic",)" + kPaperMasses + "}\n" +
                         R"({"op":"transform","method":"plausibility",)" + kPaperMasses + "}\n";
  auto r = run_tool(in);
  EXPECT_EQ(r.status, 0);
  const std::vector<std::string> expected = {
      R"({"ok":true,"p":[0.6,0.4]})",     R"({"ok":true,"value":0.4})",   R"({"ok":true,"value":0.9})",
      R"({"ok":true,"factor":0.680395})", R"({"ok":true,"ignore":true})", R"({"ok":true,"p":[0.8,0.2]})",
      R"({"ok":true,"p":[0.65,0.35]})",   R"({"ok":true,"p":[0.6,0.4]})",
  };
  EXPECT_EQ(r.lines, expected);
}

TEST(BftsmpcTool, CombineDiscountRisk) {
  const std::string m1 =
      R"([{"set":["a"],"m":0.4},{"set":["b"],"m":0.2},{"set":["a","d"],"m":0.1},{"set":["a","b","c","d"],"m":0.3}])";
  const std::string m2 = R"([{"set":["b"],"m":0.5},{"set":["c"],"m":0.2},{"set":["a","c"],"m":0.3}])";
  const std::string frame = R"("frame":["a","b","c","d"])";
  const std::string in =
      R"({"op":"combine","rule":"conjunctive",)" + frame + R"(,"inputs":[)" + m1 + "," + m2 + "]}\n" +
      R"({"op":"combine","rule":"dempster",)" + frame + R"(,"inputs":[)" + m1 + "," + m2 + "]}\n" +
      R"({"op":"discount","rate":0.1,)" + kPaperMasses + "}\n" + R"({"op":"risk","method":"tightening",)" +
      kPaperMasses + "}\n" + R"({"op":"risk","method":"most_likely","beta":0.9,)" + kPaperMasses + "}\n" +
      R"({"op":"combine","rule":"cumulative","frame":["x","y"],"inputs":[[{"set":["x"],"m":0.5},{"set":["y"],"m":0.1},{"set":["x","y"],"m":0.4}],[{"set":["x"],"m":0.1},{"set":["y"],"m":0.5},{"set":["x","y"],"m":0.4}]],"id":7})"
      "\n";
  auto r = run_tool(in);
  ASSERT_EQ(r.lines.size(), 6u);
  EXPECT_EQ(
      r.lines[0],
      R"({"ok":true,"masses":[{"set":[],"m":0.45},{"set":["a"],"m":0.15},{"set":["b"],"m":0.25},{"set":["c"],"m":0.06},{"set":["a","c"],"m":0.09}],"conflict":0.45})");
  EXPECT_EQ(
      r.lines[1],
      R"({"ok":true,"masses":[{"set":["a"],"m":0.272727},{"set":["b"],"m":0.454545},{"set":["c"],"m":0.109091},{"set":["a","c"],"m":0.163636}],"conflict":0.45})");
  EXPECT_EQ(
      r.lines[2],
      R"({"ok":true,"masses":[{"set":["keep"],"m":0.36},{"set":["change"],"m":0.09},{"set":["keep","change"],"m":0.55}]})");
  EXPECT_EQ(r.lines[3], R"({"ok":true,"beta":[0.4,0.1],"scale":[0.680395,0.561231],"active":[true,true]})");
  EXPECT_EQ(r.lines[4], R"({"ok":true,"beta":[0.9,0.0],"scale":[1.0,1.0],"active":[true,false]})");
  EXPECT_EQ(
      r.lines[5],
      R"({"ok":true,"masses":[{"set":["x"],"m":0.375},{"set":["y"],"m":0.375},{"set":["x","y"],"m":0.25}],"conflict":0.26,"id":7})");
}

TEST(BftsmpcTool, GoesOnAfterBadLinesInOrder) {
  const std::string good = R"({"op":"transform","method":"inverse_plausibility",)" + kPaperMasses + "}";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{not json", "line 1: malformed JSON"},
      {R"({"op":"transform","method":"pignistic","frame":["a","b"],"masses":[{"set":["a"],"m":1e400}]})",
       "line 3: malformed JSON"},
      {"[1,2]", "a request must be a JSON object"},
      {R"({"method":"pignistic"})", "missing key 'op'"},
      {R"({"op":"explode"})",
       "unknown op 'explode' (valid: transform, bel, pl, q, combine, discount, tightening, risk)"},
      {R"({"op":"transform","method":"magic",)" + kPaperMasses + "}", "unknown transform method 'magic'"},
      {R"({"op":"transform","method":"pignistic","frame":["keep","change"],"masses":[{"set":["keep"],"m":-0.4},{"set":["change"],"m":1.4}]})",
       "mass -0.4 of set [\"keep\"] is negative"},
      {R"({"op":"transform","method":"pignistic","frame":["keep","change"],"masses":[{"set":["keep"],"m":0.4},{"set":["change"],"m":0.4}]})",
       "masses sum to 0.8"},
      {R"({"op":"transform","method":"pignistic","frame":["keep","change"],"masses":[{"set":["stop"],"m":1}]})",
       "candidate 'stop' is not in the frame [keep, change]"},
      {R"({"op":"transform","method":"pignistic","frame":[],"masses":[]})", "frame is empty"},
      {R"({"op":"transform","method":"pignistic","frame":["a","a"],"masses":[]})", "'a' appears twice"},
      {R"({"op":"transform","method":"pignistic","frame":["a","b","c","d","e","f","g","h","i","j","k","l","m","n","o","p","q"],"masses":[{"set":["a"],"m":1}]})",
       "frame has 17 candidates, more than the maximum 16"},
      {R"({"op":"discount","rate":1.5,)" + kPaperMasses + "}", "discount_rate=1.5 must be in [0, 1]"},
      {R"({"op":"discount","rate":"x",)" + kPaperMasses + "}", "'rate' must be a number"},
      {R"({"op":"tightening","gamma":1.5,"alpha":0.2,"mu":0.5,"pl":0.9})", "gamma=1.5 must be in (0, 1)"},
      {R"({"op":"tightening","gamma":0.5,"alpha":0.2,"mu":0.5})", "missing key 'pl'"},
      {R"({"op":"risk","method":"IP",)" + kPaperMasses + "}",
       "unknown risk method 'IP' (valid: most_likely, all"},
      {R"({"op":"risk","method":"all","beta":1.0,)" + kPaperMasses + "}", "beta_all=1 must be in [0, 1)"},
      {R"({"op":"combine","rule":"dempster","frame":["a","b"],"inputs":[[{"set":["a"],"m":1}],[{"set":["b"],"m":1}]]})",
       "total conflict"},
      {R"({"op":"combine","rule":"smets","frame":["a","b"],"inputs":[]})",
       "unknown combination rule 'smets'"},
      {R"({"op":"bel",)" + kPaperMasses + R"(,"set":["keep"],"extra":1})",
       "unknown key 'extra' for op 'bel'"},
      {R"({"op":"transform","method":"pignistic","frame":["a"],"masses":[{"set":[],"m":1}]})",
       "on the empty set"},
  };
  std::string in;
  for (const auto& [line, _] : cases) in += line + "\n" + good + "\n";
  in += "\n   \n" + good;  // blank lines are skipped; the last line has no newline
  auto r = run_tool(in);
  EXPECT_EQ(r.status, 0);
  ASSERT_EQ(r.lines.size(), 2 * cases.size() + 1);
  for (size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE("case " + std::to_string(i) + ": " + cases[i].first);
    json bad = json::parse(r.lines[2 * i]);
    EXPECT_EQ(bad.at("ok"), false);
    EXPECT_NE(bad.at("error").get<std::string>().find(cases[i].second), std::string::npos) << r.lines[2 * i];
    EXPECT_EQ(r.lines[2 * i + 1], R"({"ok":true,"p":[0.6,0.4]})");
  }
  EXPECT_EQ(r.lines.back(), R"({"ok":true,"p":[0.6,0.4]})");
}

TEST(BftsmpcTool, HelpDocumentsTheProtocolAndPrecisionOption) {
  auto help = run_tool("", "--help");
  EXPECT_EQ(help.status, 0);
  std::string all;
  for (const auto& l : help.lines) all += l + "\n";
  for (const char* needle :
       {"JSON Lines", "\"op\":\"transform\"", "\"op\":\"combine\"", "\"op\":\"discount\"",
        "\"op\":\"tightening\"", "\"op\":\"risk\"", "inverse_plausibility", "--precision"}) {
    EXPECT_NE(all.find(needle), std::string::npos) << needle;
  }
  auto exact = run_tool(R"({"op":"tightening","gamma":0.5,"alpha":0.2,"mu":0.5,"pl":0.9})", "--precision 17");
  ASSERT_EQ(exact.lines.size(), 1u);
  EXPECT_EQ(exact.lines[0], R"({"ok":true,"factor":0.6803950000871885})");
  auto bad = run_tool("", "--precision 30");
  EXPECT_NE(bad.status, 0);
}
