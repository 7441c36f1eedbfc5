// Recursive-descent parser of kernel spec strings (grammar in kernel.hpp).
#include <array>
#include <cctype>
#include <map>
#include <string>
#include <vector>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/kernel.hpp"

#include "gpcomp/runtime/detail/kernel_families.hpp"

namespace gpcomp::runtime {

namespace {

struct NamedFamily {
  std::string name;
  KernelFamily family;
  bool ard;
};

// Every name a spec may use: each family, and "<name>_ard" for the stationary ones.
const std::vector<NamedFamily>& named_families() {
  static const std::vector<NamedFamily> table = [] {
    std::vector<NamedFamily> out;
    detail::for_each_family([&](auto f) {
      out.push_back({f.name, f.id, false});
      if constexpr (detail::is_stationary<decltype(f)>) out.push_back({std::string(f.name) + "_ard", f.id, true});
    });
    return out;
  }();
  return table;
}

std::string known_names() {
  std::string out;
  for (const auto& f : named_families()) {
    if (!out.empty()) out += ", ";
    out += f.name;
  }
  return out;
}

}  // namespace

class KernelParser {
 public:
  KernelParser(std::string_view spec, int input_dim) : text_(spec), input_dim_(input_dim) {}

  Kernel run() {
    if (input_dim_ < 1) {
      throw Error(ErrorCode::bad_kernel_spec, "kernel needs at least one input dimension");
    }
    skip_space();
    if (pos_ == text_.size()) fail("empty kernel spec", "expected a kernel name");
    kernel_.input_dim_ = input_dim_;
    if (current_token() == "none") {  // only as the whole spec
      pos_ += 4;
      skip_space();
      if (pos_ != text_.size()) fail_at_token("unexpected", "'none' is a whole kernel spec, not a term");
      KernelNode zero;
      zero.kind = KernelNode::Kind::zero;
      kernel_.nodes_.push_back(zero);
      kernel_.root_ = 0;
      kernel_.parameter_count_ = 0;
      kernel_.spec_ = "none";
      return std::move(kernel_);
    }
    kernel_.root_ = parse_sum();
    skip_space();
    if (pos_ != text_.size()) fail_at_token("unexpected", "expected '+', '*' or the end of the spec");
    name_parameters();
    kernel_.spec_ = canonical(kernel_.root_, KernelNode::Kind::sum);
    return std::move(kernel_);
  }

 private:
  // Each '(' costs three stack frames here and more in canonical(): a spec of a million '('
  // would overflow the stack. No kernel worth writing nests this deep.
  static constexpr int kMaxNesting = 64;
  // Each term names its hyperparameters (d of them per ARD term): a short spec of many ARD terms
  // over many inputs (a crafted model file) would otherwise allocate gigabytes of names.
  static constexpr long long kMaxParameters = 100000;

  std::string_view text_;
  int input_dim_;
  std::size_t pos_ = 0;
  int nesting_ = 0;  // '(' open at the current position
  long long parameters_ = 0;  // hyperparameters of the terms so far
  Kernel kernel_;

  [[noreturn]] void fail(const std::string& what, const std::string& expected) const {
    throw Error(ErrorCode::bad_kernel_spec, "kernel spec '" + std::string(text_) + "': " + what +
                                                " at position " + std::to_string(pos_ + 1) + " (" +
                                                expected + ")");
  }
  [[noreturn]] void fail_at_token(const std::string& what, const std::string& expected) const {
    fail(what + " '" + std::string(current_token()) + "'", expected);
  }

  std::string_view current_token() const {
    if (pos_ >= text_.size()) return "end of spec";
    std::size_t end = pos_;
    if (is_name_char(text_[end])) {
      while (end < text_.size() && is_name_char(text_[end])) ++end;
    } else {
      ++end;
    }
    return text_.substr(pos_, end - pos_);
  }

  static bool is_name_char(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  }
  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  bool accept(char c) {
    skip_space();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }

  int add_node(KernelNode node) {
    kernel_.nodes_.push_back(std::move(node));
    return static_cast<int>(kernel_.nodes_.size()) - 1;
  }

  // Joins operands into one n-ary node; a single operand stands for itself.
  int join(KernelNode::Kind kind, std::vector<int> operands) {
    if (operands.size() == 1) return operands.front();
    KernelNode node;
    node.kind = kind;
    for (int child : operands) {
      // (a + b) + c is one sum of three: flatten same-kind children.
      if (kernel_.nodes_[child].kind == kind) {
        const auto grand = kernel_.nodes_[child].children;
        node.children.insert(node.children.end(), grand.begin(), grand.end());
      } else {
        node.children.push_back(child);
      }
    }
    return add_node(std::move(node));
  }

  int parse_sum() {
    std::vector<int> operands{parse_product()};
    while (accept('+')) operands.push_back(parse_product());
    return join(KernelNode::Kind::sum, std::move(operands));
  }

  int parse_product() {
    std::vector<int> operands{parse_factor()};
    while (accept('*')) operands.push_back(parse_factor());
    return join(KernelNode::Kind::product, std::move(operands));
  }

  int parse_factor() {
    skip_space();
    if (accept('(')) {
      const std::size_t open = pos_ - 1;
      if (++nesting_ > kMaxNesting) {
        pos_ = open;
        fail("parentheses nested too deep", "at most " + std::to_string(kMaxNesting) + " levels");
      }
      const int inner = parse_sum();
      --nesting_;
      if (!accept(')')) {
        skip_space();
        if (pos_ == text_.size()) {
          pos_ = open;
          fail("unbalanced '('", "no matching ')'");
        }
        fail_at_token("unexpected", "expected ')'");
      }
      return inner;
    }
    if (pos_ == text_.size() || !is_name_char(text_[pos_])) {
      fail_at_token("unexpected", "expected a kernel name or '('");
    }
    const std::string_view name = current_token();
    for (const auto& f : named_families()) {
      if (name == f.name) {
        pos_ += name.size();
        KernelTerm term;
        term.family = f.family;
        term.ard = f.ard;
        term.length_scale_count = term.stationary() ? (f.ard ? input_dim_ : 1) : 0;
        parameters_ += term.parameter_count();
        if (parameters_ > kMaxParameters) {
          fail("too many hyperparameters", "at most " + std::to_string(kMaxParameters) + " for all terms together");
        }
        kernel_.terms_.push_back(term);
        KernelNode node;
        node.kind = KernelNode::Kind::term;
        node.term = static_cast<int>(kernel_.terms_.size()) - 1;
        return add_node(std::move(node));
      }
    }
    fail_at_token("unknown kernel", "known: " + known_names());
  }

  void name_parameters() {
    std::map<std::string, int> uses;
    for (const auto& t : kernel_.terms_) ++uses[kernel_family_name(t.family, t.ard)];
    std::map<std::string, int> seen;
    const bool prefix = kernel_.terms_.size() > 1;
    int index = 0;
    for (auto& t : kernel_.terms_) {
      t.first_parameter = index;
      std::string base = kernel_family_name(t.family, t.ard);
      std::string p;
      if (prefix) {
        p = base;
        if (uses[base] > 1) p.append("#").append(std::to_string(++seen[base]));
        p += ".";
      }
      // append() rather than operator+: GCC 12 warns falsely (-Wrestrict) on string + literal.
      const auto add = [&](std::string_view name) {
        std::string full = p;
        full.append(name);
        kernel_.parameter_names_.push_back(std::move(full));
      };
      add("signal_variance");
      if (t.ard) {
        for (int k = 0; k < t.length_scale_count; ++k) {
          add(std::string("length_scale[").append(std::to_string(k)).append("]"));
        }
      } else if (t.stationary()) {
        add("length_scale");
      }
      detail::visit_family(t.family, [&](auto f) {
        if constexpr (detail::has_own_parameter<decltype(f)>) add(f.own_parameter);
      });
      index += t.parameter_count();
    }
    kernel_.parameter_count_ = index;
  }

  std::string canonical(int node_index, KernelNode::Kind parent) const {
    const KernelNode& node = kernel_.nodes_[node_index];
    if (node.kind == KernelNode::Kind::term) {
      const KernelTerm& t = kernel_.terms_[node.term];
      return kernel_family_name(t.family, t.ard);
    }
    if (node.kind == KernelNode::Kind::zero) return "none";
    const char* op = node.kind == KernelNode::Kind::sum ? " + " : " * ";
    std::string out;
    for (std::size_t i = 0; i < node.children.size(); ++i) {
      if (i) out += op;
      out += canonical(node.children[i], node.kind);
    }
    // Only a sum inside a product needs parentheses.
    if (node.kind == KernelNode::Kind::sum && parent == KernelNode::Kind::product) {
      return "(" + out + ")";
    }
    return out;
  }
};

Kernel Kernel::parse(std::string_view spec, int input_dim) {
  return KernelParser(spec, input_dim).run();
}

const char* kernel_family_name(KernelFamily family, bool ard) {
  for (const auto& f : named_families()) {
    if (f.family == family && f.ard == ard) return f.name.c_str();
  }
  return "unknown";
}

}  // namespace gpcomp::runtime
