// Internal to the gpcomp libraries (a detail/ header: installed for them, not part of the API).
// The one walk of a kernel's sum/product expression tree, for every driver.
//
// evaluate_tree visits the nodes the root reaches, children before parents (the parser creates
// them first): a term node is filled by the driver's term(term_index, out); a sum or product node
// is its children combined elementwise, in child order. The driver's node(i) gives node i's
// storage: a double (one pair), a column segment (one row, one column of the square matrix), a
// matrix (rectangular) or a vector (diagonal). product_rule_weights gives W o dK/dK_term for the
// gradients: the product rule multiplies W by the term's siblings in every product on its path.
#pragma once

#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/kernel.hpp"

namespace gpcomp::runtime::detail {

// Nodes reachable from the root (flattening can leave unused nodes behind).
inline std::vector<bool> reachable_nodes(const Kernel& kernel) {
  std::vector<bool> used(kernel.nodes().size(), false);
  std::vector<int> stack{kernel.root()};
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    used[static_cast<std::size_t>(n)] = true;
    for (int c : kernel.nodes()[static_cast<std::size_t>(n)].children) stack.push_back(c);
  }
  return used;
}

template <class Out, class Child>
void combine_into(Out&& out, const Child& child, KernelNode::Kind kind) {
  if constexpr (std::is_arithmetic_v<std::remove_reference_t<Out>>) {
    if (kind == KernelNode::Kind::sum) out += child; else out *= child;
  } else {
    if (kind == KernelNode::Kind::sum) out += child; else out.array() *= child.array();
  }
}

template <class NodeFn, class TermFn>
void evaluate_tree(const Kernel& kernel, const std::vector<bool>& used, NodeFn&& node, TermFn&& term) {
  const auto& nodes = kernel.nodes();
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (!used[i]) continue;
    const KernelNode& n = nodes[i];
    auto&& out = node(static_cast<int>(i));
    if (n.kind == KernelNode::Kind::term) {
      term(n.term, out);
      continue;
    }
    if (n.kind == KernelNode::Kind::zero) {  // "none": the driver has sized the storage
      if constexpr (std::is_arithmetic_v<std::remove_reference_t<decltype(out)>>) {
        out = 0.0;
      } else {
        out.setZero();
      }
      continue;
    }
    out = node(n.children[0]);
    for (std::size_t c = 1; c < n.children.size(); ++c) combine_into(out, node(n.children[c]), n.kind);
  }
}

inline int term_node(const Kernel& kernel, int term) {
  for (std::size_t i = 0; i < kernel.nodes().size(); ++i) {
    const KernelNode& node = kernel.nodes()[i];
    if (node.kind == KernelNode::Kind::term && node.term == term) return static_cast<int>(i);
  }
  return -1;
}

// Path from `from` down to `target` (from first), or false if not reachable.
inline bool path_to(const Kernel& kernel, int from, int target, std::vector<int>& path) {
  path.push_back(from);
  if (from == target) return true;
  for (int c : kernel.nodes()[static_cast<std::size_t>(from)].children) {
    if (path_to(kernel, c, target, path)) return true;
  }
  path.pop_back();
  return false;
}

// The siblings of a term in every product node on the path from the root down to it.
inline std::vector<int> product_siblings(const Kernel& kernel, int term) {
  std::vector<int> path;
  path_to(kernel, kernel.root(), term_node(kernel, term), path);
  std::vector<int> siblings;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const KernelNode& node = kernel.nodes()[static_cast<std::size_t>(path[i])];
    if (node.kind != KernelNode::Kind::product) continue;
    for (int c : node.children) {
      if (c != path[i + 1]) siblings.push_back(c);
    }
  }
  return siblings;
}

// W o dK/dK_term: w itself for a term below no product, else scratch = w o (siblings' values).
template <class Values>
const Eigen::MatrixXd& product_rule_weights(const Kernel& kernel, int term, const Eigen::MatrixXd& w,
                                            const Values& node_values, Eigen::MatrixXd& scratch) {
  const std::vector<int> siblings = product_siblings(kernel, term);
  if (siblings.empty()) return w;
  scratch.resize(w.rows(), w.cols());
  scratch.array() = w.array() * node_values[static_cast<std::size_t>(siblings[0])].array();
  for (std::size_t s = 1; s < siblings.size(); ++s) {
    scratch.array() *= node_values[static_cast<std::size_t>(siblings[s])].array();
  }
  return scratch;
}

}  // namespace gpcomp::runtime::detail
