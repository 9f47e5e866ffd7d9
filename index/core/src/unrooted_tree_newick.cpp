#include <cctype>

#include "posetree/core/unrooted_tree.h"

namespace posetree {
namespace {

constexpr std::size_t kMaxNewickNodes = 1 << 22;

struct RawNode {
  std::int64_t label = -1;  // leaves only
  std::vector<int> children;
};

}  // namespace

Result<LabelledTree> parse_newick(std::string_view text, const std::string& path) {
  std::vector<RawNode> nodes;
  std::vector<int> open;  // inner nodes whose ')' is still to come
  std::size_t i = 0;
  const auto fail = [&](const std::string& what) {
    return Error{path + ": Newick, character " + std::to_string(i) + ": " + what};
  };
  const auto skip_spaces = [&] {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
  };
  const auto skip_length = [&] {
    skip_spaces();
    if (i < text.size() && text[i] == ':') {
      ++i;
      while (i < text.size() &&
             (std::isdigit(static_cast<unsigned char>(text[i])) || text[i] == '.' ||
              text[i] == '-' || text[i] == '+' || text[i] == 'e' || text[i] == 'E')) {
        ++i;
      }
    }
    skip_spaces();
  };
  int root = -1;
  bool expect_item = true;  // after '(' or ',': a leaf or a '(' must follow
  skip_spaces();
  while (i < text.size() && text[i] != ';') {
    if (nodes.size() >= kMaxNewickNodes) return fail("too many nodes");
    const char c = text[i];
    if (c == '(') {
      if (!expect_item) return fail("'(' where ',' or ')' was expected");
      nodes.emplace_back();
      const int id = static_cast<int>(nodes.size()) - 1;
      if (open.empty()) {
        if (root >= 0) return fail("more than one tree");
        root = id;
      } else {
        nodes[open.back()].children.push_back(id);
      }
      open.push_back(id);
      ++i;
      skip_spaces();
    } else if (c == ',' || c == ')') {
      if (expect_item) return fail("empty subtree");
      if (open.empty()) return fail("unbalanced ')'");
      ++i;
      if (c == ')') {
        open.pop_back();
        // An inner node's label (support value) is skipped, as is its length.
        while (i < text.size() &&
               (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '.'))
          ++i;
        skip_length();
        expect_item = false;
      } else {
        skip_spaces();
        expect_item = true;
      }
    } else if (std::isdigit(static_cast<unsigned char>(c))) {
      if (!expect_item || open.empty()) return fail("a leaf where ',' or ')' was expected");
      std::int64_t v = 0;
      while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) {
        if (v > (std::int64_t{1} << 50)) return fail("leaf label too large");
        v = v * 10 + (text[i++] - '0');
      }
      nodes.emplace_back();
      nodes.back().label = v;
      nodes[open.back()].children.push_back(static_cast<int>(nodes.size()) - 1);
      skip_length();
      expect_item = false;
    } else {
      return fail(std::string("unexpected '") + c + "' (leaf labels must be frame numbers)");
    }
  }
  if (i >= text.size()) return fail("no ';' at the end");
  if (!open.empty() || root < 0) return fail("unbalanced '('");
  for (++i; i < text.size(); ++i) {
    if (!std::isspace(static_cast<unsigned char>(text[i]))) return fail("text after the final ';'");
  }

  LabelledTree out;
  std::vector<int> id(nodes.size(), -1);
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    if (nodes[k].label >= 0) {
      id[k] = static_cast<int>(out.labels.size());
      out.labels.push_back(nodes[k].label);
    }
  }
  const int n = static_cast<int>(out.labels.size());
  UnrootedTree& t = out.tree;
  t.leaf_count = n;
  t.node_count = n;
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    if (nodes[k].label < 0) id[k] = t.node_count++;
  }
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    for (int c : nodes[k].children) t.edges.push_back({id[k], id[c]});
  }
  // A rooted binary tree: the root's two edges become one.
  if (nodes[root].children.size() == 2 && n > 2) {
    const int a = id[nodes[root].children[0]];
    const int b = id[nodes[root].children[1]];
    std::vector<std::array<int, 2>> kept;
    for (const auto& e : t.edges) {
      if (e[0] != id[root]) kept.push_back(e);
    }
    kept.push_back({a, b});
    // The root was an inner id; move the last inner id into its place to keep ids dense.
    const int last = t.node_count - 1;
    for (auto& e : kept) {
      for (int& v : e) v = v == last ? id[root] : v;
    }
    t.edges = std::move(kept);
    --t.node_count;
  }
  if (Status s = validate_tree(t); !s)
    return Error{path + ": Newick is not a binary tree (" + s.error().message + ")"};
  return out;
}

}  // namespace posetree
