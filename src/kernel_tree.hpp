// Walking a kernel's expression tree: which nodes the root reaches, where a term sits, and the
// path down to it (the product rule needs the siblings along that path). Shared by the square
// (kernel_matrix.cpp) and rectangular (cross_kernel.cpp) kernel matrices.
#pragma once

#include <vector>

#include "gpcomp/runtime/kernel.hpp"

namespace gpcomp::detail {

// Nodes reachable from the root (flattening can leave unused nodes behind).
inline std::vector<bool> reachable_nodes(const Kernel& kernel) {
  std::vector<bool> used(kernel.nodes().size(), false);
  std::vector<int> stack{kernel.root()};
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    used[n] = true;
    for (int c : kernel.nodes()[n].children) stack.push_back(c);
  }
  return used;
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
  for (int c : kernel.nodes()[from].children) {
    if (path_to(kernel, c, target, path)) return true;
  }
  path.pop_back();
  return false;
}

// The nodes whose values multiply a term's weights: its siblings in every product node on the
// path from the root down to it.
inline std::vector<int> product_siblings(const Kernel& kernel, int term) {
  std::vector<int> path;
  path_to(kernel, kernel.root(), term_node(kernel, term), path);
  std::vector<int> siblings;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const KernelNode& node = kernel.nodes()[path[i]];
    if (node.kind != KernelNode::Kind::product) continue;
    for (int c : node.children) {
      if (c != path[i + 1]) siblings.push_back(c);
    }
  }
  return siblings;
}

}  // namespace gpcomp::detail
