#include "kdl_chain.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>

#include <console_bridge/console.h>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <kdl/segment.hpp>
#include <urdf_parser/urdf_parser.h>

#include "gpcomp/runtime/error.hpp"

#if !defined(EIGEN_MAX_ALIGN_BYTES) || EIGEN_MAX_ALIGN_BYTES != 16
#error "kdl_chain.cpp must be compiled with EIGEN_MAX_ALIGN_BYTES=16, as liborocos-kdl is (see kdl_chain.hpp)"
#endif

namespace gpcomp::dynamics::detail {
namespace {

// Collects urdfdom's console_bridge messages during a parse, so that they end up in the error
// instead of on stderr.
class CollectingHandler final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
    errors = errors || level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR;
  }
  std::string messages;
  bool errors = false;
};

KDL::Vector to_kdl(const urdf::Vector3& v) { return KDL::Vector(v.x, v.y, v.z); }

KDL::Frame to_kdl(const urdf::Pose& p) {
  return KDL::Frame(KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w), to_kdl(p.position));
}

[[noreturn]] void bad(const std::string& source, const std::string& what) {
  throw Error(ErrorCode::bad_model, std::string(source).append(": ").append(what));
}

// Bounds far beyond any robot, which keep the dynamics of any state a controller meets (|q|, |dq|,
// |ddq| up to 10^3) within the range of a double. A value outside them is a broken file, not a
// robot: refused rather than turned into infinite or NaN torques later.
constexpr double kMaxLength = 1e4;    // [m], every origin offset
constexpr double kMaxMass = 1e6;      // [kg]
constexpr double kMaxInertia = 1e9;   // [kg m^2], each entry of the rotational inertia

std::string text_of(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

std::string text_of(const urdf::Vector3& v) {
  std::ostringstream text;
  text << '(' << v.x << ' ' << v.y << ' ' << v.z << ')';
  return text.str();
}

void check_origin(const urdf::Pose& pose, const std::string& where, const std::string& source) {
  const urdf::Vector3& p = pose.position;
  if (!(std::abs(p.x) <= kMaxLength && std::abs(p.y) <= kMaxLength && std::abs(p.z) <= kMaxLength)) {
    bad(source, where + ": origin xyz " + text_of(p) + " must be finite and within " + text_of(kMaxLength) + " m");
  }
  const urdf::Rotation& r = pose.rotation;
  if (!(std::isfinite(r.x) && std::isfinite(r.y) && std::isfinite(r.z) && std::isfinite(r.w))) {
    bad(source, where + ": origin rpy is not finite");
  }
}

// The joint's numbers, before KDL sees them: KDL normalises the axis, so a zero axis would
// become NaN without a word.
void check_joint(const urdf::Joint& joint, const std::string& source) {
  const std::string where = "joint '" + joint.name + "'";
  check_origin(joint.parent_to_joint_origin_transform, where, source);
  const bool moves = joint.type == urdf::Joint::REVOLUTE || joint.type == urdf::Joint::CONTINUOUS ||
                     joint.type == urdf::Joint::PRISMATIC;
  if (!moves) return;  // fixed; the other types are refused by to_kdl_joint
  const urdf::Vector3& a = joint.axis;
  const double norm = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
  if (!(std::isfinite(norm) && norm > 1e-9)) {
    bad(source, where + ": axis " + text_of(a) + " must be a finite, non-zero direction");
  }
  if (const auto& limits = joint.limits) {
    // A continuous joint's lower and upper are not used (the URDF specification), so not checked.
    const bool bounded = joint.type != urdf::Joint::CONTINUOUS;
    if (bounded && (std::isnan(limits->lower) || std::isnan(limits->upper) || limits->lower > limits->upper)) {
      bad(source, where + ": limit lower " + text_of(limits->lower) + " and upper " + text_of(limits->upper) +
                      " must be numbers with lower <= upper");
    }
    if (!(limits->effort >= 0.0) || !(limits->velocity >= 0.0)) {
      bad(source, where + ": limit effort " + text_of(limits->effort) + " and velocity " + text_of(limits->velocity) +
                      " must not be negative or NaN");
    }
  }
}

// A link's <inertial>: a mass in [0, kMaxMass] and a rotational inertia that some body can have
// (symmetric positive semi-definite, which implies the triangle inequalities only up to rounding:
// checked through the eigenvalues of the 3 x 3 matrix, with a tolerance relative to its size).
void check_inertial(const urdf::Link& link, const std::string& source) {
  if (!link.inertial) return;
  const urdf::Inertial& i = *link.inertial;
  const std::string where = "link '" + link.name + "' <inertial>";
  if (!(i.mass >= 0.0 && i.mass <= kMaxMass)) {
    bad(source, where + ": mass " + text_of(i.mass) + " must be in [0, " + text_of(kMaxMass) + "] kg");
  }
  check_origin(i.origin, where, source);
  const double entries[6] = {i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz};
  for (double entry : entries) {
    if (!(std::abs(entry) <= kMaxInertia)) {
      bad(source, where + ": inertia entry " + text_of(entry) + " must be finite and within " + text_of(kMaxInertia) +
                      " kg m^2");
    }
  }
  Eigen::Matrix3d inertia;
  inertia << i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz;
  const Eigen::Vector3d eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(inertia, Eigen::EigenvaluesOnly).eigenvalues();
  const double scale = std::max(1.0, inertia.cwiseAbs().maxCoeff());
  if (eigenvalues.minCoeff() < -1e-9 * scale) {
    bad(source, where + ": the inertia (ixx " + text_of(i.ixx) + ", iyy " + text_of(i.iyy) + ", izz " + text_of(i.izz) +
                    ", ixy " + text_of(i.ixy) + ", ixz " + text_of(i.ixz) + ", iyz " + text_of(i.iyz) +
                    ") is not positive semi-definite: no body has it");
  }
}

// The byte offset of the first byte that breaks UTF-8 (RFC 3629: no overlong forms, no
// surrogates, nothing above U+10FFFF), or of the first NUL; text.size() when there is none.
// TinyXML 2.6 (urdfdom's XML parser) skips a multi-byte character by its lead byte alone, so a
// truncated one at the end of the text makes it read past the end of the buffer; and it stops
// at a NUL, silently parsing half a file.
std::size_t first_bad_byte(const std::string& text) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const auto continuation = [&](std::size_t k) { return k < text.size() && (byte(k) & 0xC0) == 0x80; };
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char lead = byte(i);
    if (lead == 0) return i;
    if (lead < 0x80) {
      ++i;
      continue;
    }
    std::size_t length = 0;
    unsigned char low = 0x80, high = 0xBF;  // the range of the second byte
    if (lead >= 0xC2 && lead <= 0xDF) {
      length = 2;
    } else if (lead >= 0xE0 && lead <= 0xEF) {
      length = 3;
      if (lead == 0xE0) low = 0xA0;   // overlong
      if (lead == 0xED) high = 0x9F;  // surrogates
    } else if (lead >= 0xF0 && lead <= 0xF4) {
      length = 4;
      if (lead == 0xF0) low = 0x90;   // overlong
      if (lead == 0xF4) high = 0x8F;  // above U+10FFFF
    } else {
      return i;
    }
    if (i + 1 >= text.size() || byte(i + 1) < low || byte(i + 1) > high) return i;
    for (std::size_t k = 2; k < length; ++k) {
      if (!continuation(i + k)) return i;
    }
    i += length;
  }
  return text.size();
}

KDL::Joint to_kdl_joint(const urdf::Joint& joint, const std::string& source) {
  check_joint(joint, source);
  if (joint.mimic) bad(source, "joint '" + joint.name + "' has <mimic>, which a serial chain model does not support");
  const KDL::Frame origin = to_kdl(joint.parent_to_joint_origin_transform);
  switch (joint.type) {
    case urdf::Joint::FIXED: return KDL::Joint(joint.name, KDL::Joint::None);
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Joint(joint.name, origin.p, origin.M * to_kdl(joint.axis), KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC:
      return KDL::Joint(joint.name, origin.p, origin.M * to_kdl(joint.axis), KDL::Joint::TransAxis);
    default: break;
  }
  bad(source, "joint '" + joint.name + "' is floating, planar or of unknown type; only revolute, continuous, " +
                  "prismatic and fixed joints are supported");
}

// kdl_parser's conversion: the URDF gives the rotational inertia about the centre of mass in the
// inertial frame; KDL wants it about the centre of mass in the link frame.
KDL::RigidBodyInertia to_kdl_inertia(const urdf::Link& link) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& i = *link.inertial;
  const KDL::Frame origin = to_kdl(i.origin);
  const KDL::RotationalInertia about_com_inertial_axes(i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz);
  // A massless body rotated: the rotation of the inertia tensor alone.
  const KDL::RotationalInertia about_com_link_axes =
      (origin.M * KDL::RigidBodyInertia(0.0, KDL::Vector::Zero(), about_com_inertial_axes)).getRotationalInertia();
  return KDL::RigidBodyInertia(i.mass, origin.p, about_com_link_axes);
}

}  // namespace

struct KdlChain::Impl {
  std::string source;
  std::string base;
  std::string tip;
  KDL::Vector gravity;
  KDL::Chain chain;
  std::vector<std::string> joint_names;
  std::unique_ptr<KDL::ChainIdSolver_RNE> solver;
  std::unique_ptr<KDL::ChainDynParam> parameters;
  // Scratch of the solver calls (mutable: the calls are logically const).
  mutable KDL::JntArray q, dq, ddq, tau;
  mutable KDL::JntSpaceInertiaMatrix m;
  mutable KDL::Wrenches external;
};

KdlChain::KdlChain(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
KdlChain::~KdlChain() = default;

std::unique_ptr<KdlChain> KdlChain::from_urdf(const std::string& xml, const std::string& base_name,
                                              const std::string& tip_name, const double gravity[3],
                                              const std::string& source) {
  if (const std::size_t at = first_bad_byte(xml); at != xml.size()) {
    const std::size_t line_start = at == 0 ? 0 : xml.rfind('\n', at - 1) + 1;  // npos + 1 == 0
    const auto line = 1 + std::count(xml.begin(), xml.begin() + static_cast<std::ptrdiff_t>(at), '\n');
    bad(source + ":" + std::to_string(line) + ":" + std::to_string(at - line_start + 1),
        std::string("not a valid URDF: ") + (xml[at] == '\0' ? "a NUL byte" : "a byte that is not UTF-8"));
  }
  urdf::ModelInterfaceSharedPtr model;
  {
    CollectingHandler handler;
    console_bridge::useOutputHandler(&handler);
    model = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
    if (!model) bad(source, "not a valid URDF" + (handler.messages.empty() ? std::string() : " (" + handler.messages + ")"));
    // urdfdom reports some errors and still returns a model: a <mass value="nan"/> is logged as
    // "not a float" and the link comes back with mass 0. An error is an error.
    if (handler.errors) bad(source, "not a valid URDF (" + handler.messages + ")");
  }
  const urdf::LinkConstSharedPtr root = model->getRoot();
  if (!root) bad(source, "the URDF has no root link");

  const auto find_link = [&](const std::string& name, const char* role) {
    urdf::LinkConstSharedPtr link = model->getLink(name);
    if (!link) {
      std::vector<std::string> names;
      for (const auto& [n, l] : model->links_) names.push_back(n);
      std::sort(names.begin(), names.end());
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      bad(source, std::string("no ").append(role).append(" link '").append(name).append("'; the links are: ").append(list));
    }
    return link;
  };
  const urdf::LinkConstSharedPtr base = base_name.empty() ? root : find_link(base_name, "base");
  urdf::LinkConstSharedPtr tip;
  if (tip_name.empty()) {
    std::vector<std::string> leaves;
    for (const auto& [name, link] : model->links_) {
      if (link->child_links.empty()) leaves.push_back(name);
    }
    std::sort(leaves.begin(), leaves.end());
    if (leaves.size() != 1) {
      std::string list;
      for (const auto& n : leaves) list += (list.empty() ? "" : ", ") + n;
      bad(source, "the URDF is a tree with several leaf links (" + list + "): choose one with UrdfChainOptions::tip");
    }
    tip = model->getLink(leaves.front());
  } else {
    tip = find_link(tip_name, "tip");
  }

  // Walk up from the tip to the base.
  std::vector<urdf::LinkConstSharedPtr> links;  // tip first, base excluded
  for (urdf::LinkConstSharedPtr link = tip; link != base; link = link->getParent()) {
    if (!link->getParent()) bad(source, "link '" + base->name + "' is not above link '" + tip->name + "' in the tree");
    // urdfdom accepts a loop of links beside a proper root (each has a parent, so no second root).
    if (links.size() > model->links_.size()) bad(source, "the links above '" + tip->name + "' form a loop");
    links.push_back(link);
  }
  std::reverse(links.begin(), links.end());

  auto impl = std::make_unique<Impl>();
  impl->source = source;
  impl->base = base->name;
  impl->tip = tip->name;
  impl->gravity = KDL::Vector(gravity[0], gravity[1], gravity[2]);
  for (const auto& link : links) {
    const urdf::Joint& joint = *link->parent_joint;
    const KDL::Joint kdl_joint = to_kdl_joint(joint, source);
    check_inertial(*link, source);
    impl->chain.addSegment(KDL::Segment(link->name, kdl_joint, to_kdl(joint.parent_to_joint_origin_transform),
                                        to_kdl_inertia(*link)));
    if (kdl_joint.getType() != KDL::Joint::None) impl->joint_names.push_back(joint.name);
  }
  const unsigned n = impl->chain.getNrOfJoints();
  if (n == 0) bad(source, "the chain from '" + impl->base + "' to '" + impl->tip + "' has no moving joint");
  impl->solver = std::make_unique<KDL::ChainIdSolver_RNE>(impl->chain, impl->gravity);
  impl->parameters = std::make_unique<KDL::ChainDynParam>(impl->chain, impl->gravity);
  impl->m.resize(n);
  impl->q.resize(n);
  impl->dq.resize(n);
  impl->ddq.resize(n);
  impl->tau.resize(n);
  impl->external.assign(impl->chain.getNrOfSegments(), KDL::Wrench::Zero());
  return std::unique_ptr<KdlChain>(new KdlChain(std::move(impl)));
}

unsigned KdlChain::dof() const { return impl_->chain.getNrOfJoints(); }
const std::vector<std::string>& KdlChain::joint_names() const { return impl_->joint_names; }
const std::string& KdlChain::base() const { return impl_->base; }
const std::string& KdlChain::tip() const { return impl_->tip; }

int KdlChain::inverse_dynamics(const double* q, const double* dq, const double* ddq, double* tau) const {
  const unsigned n = dof();
  for (unsigned i = 0; i < n; ++i) {
    impl_->q(i) = q[i];
    impl_->dq(i) = dq[i];
    impl_->ddq(i) = ddq[i];
  }
  const int status = impl_->solver->CartToJnt(impl_->q, impl_->dq, impl_->ddq, impl_->external, impl_->tau);
  for (unsigned i = 0; i < n; ++i) tau[i] = impl_->tau(i);
  return status;
}

std::string KdlChain::error_text(int status) const { return impl_->solver->strError(status); }

int KdlChain::mass_matrix(const double* q, double* m) const {
  const unsigned n = dof();
  for (unsigned i = 0; i < n; ++i) impl_->q(i) = q[i];
  const int status = impl_->parameters->JntToMass(impl_->q, impl_->m);
  for (unsigned j = 0; j < n; ++j) {
    for (unsigned i = 0; i < n; ++i) m[j * n + i] = impl_->m(i, j);
  }
  return status;
}

double KdlChain::potential_energy(const double* q) const {
  KDL::Frame frame = KDL::Frame::Identity();
  double energy = 0.0;
  unsigned j = 0;
  for (unsigned s = 0; s < impl_->chain.getNrOfSegments(); ++s) {
    const KDL::Segment& segment = impl_->chain.getSegment(s);
    const bool moves = segment.getJoint().getType() != KDL::Joint::None;
    frame = frame * segment.pose(moves ? q[j++] : 0.0);
    const KDL::RigidBodyInertia& inertia = segment.getInertia();
    energy -= inertia.getMass() * KDL::dot(impl_->gravity, frame * inertia.getCOG());
  }
  return energy;
}

double KdlChain::total_mass() const {
  double mass = 0.0;
  for (unsigned s = 0; s < impl_->chain.getNrOfSegments(); ++s) mass += impl_->chain.getSegment(s).getInertia().getMass();
  return mass;
}

std::vector<KdlChain::Body> KdlChain::bodies() const {
  std::vector<Body> bodies;
  KDL::Frame pending = KDL::Frame::Identity();  // the segment tip so far, in the last body's frame (or the base's)
  KDL::RigidBodyInertia inertia = KDL::RigidBodyInertia::Zero();
  const auto close_body = [&] {
    if (bodies.empty()) return;
    Body& body = bodies.back();
    const KDL::Vector h = inertia.getMass() * inertia.getCOG();
    const KDL::RotationalInertia i = inertia.getRotationalInertia();
    const double values[10] = {inertia.getMass(), h.x(), h.y(), h.z(), i.data[0], i.data[1], i.data[2], i.data[4], i.data[5], i.data[8]};
    std::copy(values, values + 10, body.inertial);
  };
  for (unsigned s = 0; s < impl_->chain.getNrOfSegments(); ++s) {
    const KDL::Segment& segment = impl_->chain.getSegment(s);
    const KDL::Joint& joint = segment.getJoint();
    const KDL::Frame at_zero = segment.pose(0.0);
    if (joint.getType() == KDL::Joint::None) {
      pending = pending * at_zero;
      if (!bodies.empty()) inertia = inertia + pending * segment.getInertia();
      continue;
    }
    close_body();
    const KDL::Frame before = pending * at_zero;
    const KDL::Vector axis = at_zero.M.Inverse(joint.JointAxis());
    // The regressor's joint model, frame(q) = frame(0) then the motion about or along the axis
    // in its own frame, must reproduce KDL's.
    const double probe = 0.7;
    const bool prismatic = joint.getType() == KDL::Joint::TransAxis;
    const KDL::Frame motion = prismatic ? KDL::Frame(axis * probe) : KDL::Frame(KDL::Rotation::Rot2(axis, probe));
    if (!KDL::Equal(segment.pose(probe), at_zero * motion, 1e-9)) {
      bad(impl_->source, "joint '" + joint.getName() + "': its axis does not pass through its frame's origin");
    }
    Body body;
    body.joint = joint.getName();
    body.prismatic = prismatic;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) body.rotation[3 * r + c] = before.M(r, c);
      body.translation[r] = before.p(r);
      body.axis[r] = axis(r);
    }
    bodies.push_back(body);
    pending = KDL::Frame::Identity();
    inertia = segment.getInertia();
  }
  close_body();
  return bodies;
}

}  // namespace gpcomp::dynamics::detail
