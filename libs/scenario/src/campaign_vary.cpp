#include "bftsmpc/scenario/campaign_vary.hpp"

#include <algorithm>
#include <random>
#include <sstream>

#include "bftsmpc/common/yaml_reader.hpp"

namespace bftsmpc::scenario {

namespace {

double uniform(std::mt19937_64& g, double lo, double hi) {
  const double u = static_cast<double>(g() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

/// Follows one `name` or `name[sel]` segment from `node`; the error names the segment.
Result<YAML::Node> step_into(const YAML::Node& node, const std::string& segment) {
  const auto open = segment.find('[');
  const std::string name = segment.substr(0, open);
  if (!node.IsMap() || !node[name]) return make_error("'" + name + "' not found");
  YAML::Node child = node[name];
  if (open == std::string::npos) return child;
  if (segment.back() != ']') return make_error("'" + segment + "': expected name[selector]");
  const std::string sel = segment.substr(open + 1, segment.size() - open - 2);
  if (!child.IsSequence()) return make_error("'" + name + "' is not a list");
  if (!sel.empty() && std::all_of(sel.begin(), sel.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    const std::size_t i = std::stoul(sel);
    if (i >= child.size())
      return make_error("'" + segment + "': index out of range (" + std::to_string(child.size()) + " entries)");
    return child[i];
  }
  std::string names;
  for (std::size_t i = 0; i < child.size(); ++i)
    for (const char* field : {"id", "name", "tp"})
      if (child[i].IsMap() && child[i][field] && child[i][field].IsScalar()) {
        const std::string v = child[i][field].Scalar();
        if (v == sel) return child[i];
        names += (names.empty() ? "" : ", ") + v;
      }
  return make_error("'" + segment + "': no entry with id/name/tp '" + sel + "' (present: " + names + ")");
}

Result<YAML::Node> resolve(const YAML::Node& root, const std::string& key) {
  YAML::Node n = root;
  std::stringstream ss(key);
  for (std::string seg; std::getline(ss, seg, '.');) {
    auto next = step_into(n, seg);
    if (!next) return next;
    n.reset(next.value());  // rebinds; operator= would overwrite the node's content
  }
  return n;
}

Result<double> number_at(const YAML::Node& n) {
  if (!n.IsScalar()) return make_error("not a number (" + yaml::describe(n) + ")");
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    return make_error("not a number (" + yaml::describe(n) + ")");
  }
}

Status apply_offset(YAML::Node n, double u) {
  auto v = number_at(n);
  if (!v) return make_error(v.error().message);
  n = v.value() + u;
  return Ok{};
}

Status apply_masses_offset(YAML::Node kf, const VaryEntry& e, std::mt19937_64& g) {
  if (!kf.IsMap() || !kf["masses"] || !kf["masses"].IsMap() || !kf["uncertainty"])
    return make_error("not a keyframe {t_s, masses, uncertainty}");
  std::vector<YAML::Node> nodes;
  for (auto it = kf["masses"].begin(); it != kf["masses"].end(); ++it) nodes.push_back(it->second);
  nodes.push_back(kf["uncertainty"]);
  std::vector<double> v;
  double total = 0.0;
  for (const auto& n : nodes) {
    auto x = number_at(n);
    if (!x) return make_error(x.error().message);
    v.push_back(x.value());
    total += x.value();
  }
  double sum = 0.0;
  for (double& x : v) {
    x = std::max(0.0, x + uniform(g, e.lo, e.hi));
    sum += x;
  }
  for (std::size_t i = 0; i < nodes.size(); ++i) nodes[i] = sum > 0.0 ? v[i] * total / sum : total / v.size();
  return Ok{};
}

}  // namespace

Result<VarySpec> load_vary_file(const std::string& path) {
  auto doc = yaml::load_file(path, "vary file");
  if (!doc) return make_error(doc.error().message);
  yaml::Reader r(path);
  VarySpec spec;
  spec.file = path;
  const YAML::Node& root = doc.value();
  if (r.map(root, "", {"scenario", "vary"})) {
    spec.scenario = r.string(root, "", "scenario");
    r.sequence(root, "", "vary", 1, SIZE_MAX, [&](const YAML::Node& item, const std::string& p, std::size_t) {
      VaryEntry e;
      e.line = item.Mark().line + 1;
      const bool has_offset = item.IsMap() && item["offset"], has_masses = item.IsMap() && item["masses_offset"];
      if (!r.map(item, p, {"key"}, {"offset", "masses_offset"})) return;
      e.key = r.string(item, p, "key");
      if (has_offset == has_masses) {
        r.error(item, p, "give exactly one of offset: [lo, hi] and masses_offset: w");
        return;
      }
      if (has_offset) {
        std::vector<double> lh;
        r.sequence(item, p, "offset", 2, 2, [&](const YAML::Node& x, const std::string& q, std::size_t) {
          lh.push_back(r.number_node(x, q, -1e6, 1e6));
        });
        if (lh.size() == 2 && lh[0] > lh[1]) r.error(item["offset"], yaml::join_path(p, "offset"), "lo > hi");
        if (lh.size() == 2) e.lo = lh[0], e.hi = lh[1];
      } else {
        e.op = VaryEntry::Op::masses_offset;
        const double w = r.number(item, p, "masses_offset", 0.0, 0.5);
        e.lo = -w;
        e.hi = w;
      }
      spec.entries.push_back(e);
    });
  }
  if (auto st = r.status(); !st) return make_error(st.error().message);
  return spec;
}

Result<std::string> vary_scenario(const std::string& text, const VarySpec& spec, std::uint64_t seed) {
  auto doc = yaml::parse(text, "scenario");
  if (!doc) return make_error(doc.error().message);
  YAML::Node root = YAML::Clone(doc.value());
  std::mt19937_64 g(seed);
  for (std::size_t i = 0; i < spec.entries.size(); ++i) {
    const VaryEntry& e = spec.entries[i];
    const std::string where = spec.file + ":" + std::to_string(e.line) + ": vary[" + std::to_string(i) + "].key '" +
                              e.key + "': ";
    auto n = resolve(root, e.key);
    if (!n) return make_error(where + n.error().message);
    Status st = e.op == VaryEntry::Op::offset ? apply_offset(n.value(), uniform(g, e.lo, e.hi))
                                              : apply_masses_offset(n.value(), e, g);
    if (!st) return make_error(where + st.error().message);
  }
  root["seed"] = seed;
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  return std::string("# varied by ") + spec.file + " for seed " + std::to_string(seed) + "\n" + out.c_str() + "\n";
}

}  // namespace bftsmpc::scenario
