#include "gpcomp/options/tracking_settings.hpp"

#include <cmath>
#include <exception>
#include <memory>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/dataset.hpp"

namespace gpcomp::options {

using runtime::AddTrigger;
using runtime::BasisFamily;
using runtime::Model;

namespace {

// Whether the whole of `text` is one finite number (then in `value`).
bool whole_number(const std::string& text, double& value) {
  std::size_t used = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == text.size() && std::isfinite(value);
}

// The items of a comma-separated list (train::split_names), or a usage error `refusal` for an
// empty item.
std::vector<std::string> comma_items(const std::string& text, const std::string& refusal) {
  try {
    return train::split_names(text);
  } catch (const Error&) {
    throw Error(ErrorCode::usage, refusal);
  }
}

// The online controllers of `text` (see TrackingSettings::online) into the plan.
void parse_online(const std::string& text, TrackingPlan& t) {
  const std::string expected = ": expected window:C (C >= 1), sparse, local:NBAR[:MAXPOINTS] (NBAR, MAXPOINTS >= 1), "
                               "one of window and sparse with local (comma-separated), or off";
  const auto count = [&](const std::string& part, std::size_t from, double& value) {
    return whole_number(part.substr(from), value) && value >= 1.0 && value == std::floor(value) && value < 1e12;
  };
  t.online = OnlineMode::off;
  t.local_experts = false;
  t.online_options.capacity = 1;
  if (text == "off") return;
  for (const std::string& part : comma_items(text, "TrackingSettings::online " + text + expected)) {
    double value = 0.0;
    if (part == "sparse" && t.online == OnlineMode::off) {
      t.online = OnlineMode::sparse;
    } else if (part.rfind("window:", 0) == 0 && t.online == OnlineMode::off && count(part, 7, value)) {
      t.online = OnlineMode::window;
      t.online_options.capacity = static_cast<Eigen::Index>(value);
    } else if (part.rfind("local:", 0) == 0 && !t.local_experts) {
      const std::size_t colon = part.find(':', 6);
      double points = 0.0;
      if (!count(part.substr(0, colon), 6, value) || (colon != std::string::npos && !count(part, colon + 1, points))) {
        throw Error(ErrorCode::usage, "TrackingSettings::online " + text + expected);
      }
      t.local_experts = true;
      t.local_options.expert_size = static_cast<Eigen::Index>(value);
      t.local_options.max_points = colon != std::string::npos ? static_cast<Eigen::Index>(points) : 20 * t.local_options.expert_size;
    } else {
      throw Error(ErrorCode::usage, "TrackingSettings::online " + text + expected);
    }
  }
}

void check_names(const TrackingSettings& s) {
  const auto one_of = [](const std::string& value, std::initializer_list<const char*> names, const char* field) {
    std::string expected;
    for (const char* name : names) {
      if (value == name) return;
      expected += expected.empty() ? name : std::string(", ") + name;
    }
    throw Error(ErrorCode::usage, std::string("TrackingSettings::") + field + " '" + value + "': expected " + expected);
  };
  one_of(s.plant, {"pendulum", "planar2"}, "plant");
  one_of(s.query, {"auto", "commanded", "desired"}, "query");
  one_of(s.policy, {"full", "confidence", "schedule"}, "policy");
  const auto positive_or_zero = [](double value, const char* field) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
      throw Error(ErrorCode::usage, std::string("TrackingSettings::") + field + " must be a finite number >= 0");
    }
  };
  positive_or_zero(s.amplitude, "amplitude");
  positive_or_zero(s.duration, "duration");
  positive_or_zero(s.dt, "dt");
  positive_or_zero(s.gain_ceiling, "gain_ceiling");
  positive_or_zero(s.retrain_every, "retrain_every");
  if (!(s.gain_rate > 0.0) || !std::isfinite(s.gain_rate)) {
    throw Error(ErrorCode::usage, "TrackingSettings::gain_rate must be a finite number > 0");
  }
  if (!(s.online_forgetting > 0.0 && s.online_forgetting <= 1.0)) {
    throw Error(ErrorCode::usage, "TrackingSettings::online_forgetting must be in (0, 1]");
  }
}

// The schedule compared with fixed gains: from the scenario's gains up to the ceiling.
sim::TrackingOptions::GainSchedule schedule_gains(const TrackingSettings& s, const sim::PdGains& floor) {
  sim::TrackingOptions::GainSchedule gains;
  gains.enabled = true;
  gains.floor = floor;
  gains.kp_ceiling = s.gain_ceiling > 0.0 ? s.gain_ceiling : 4.0 * floor.kp;
  gains.rate = s.gain_rate;
  if (gains.kp_ceiling < gains.floor.kp) {
    throw Error(ErrorCode::usage, "TrackingSettings::gain_ceiling " + std::to_string(gains.kp_ceiling) +
                                      " is below the scenario's kp " + std::to_string(gains.floor.kp));
  }
  return gains;
}

}  // namespace

sim::TrackingOptions::PayloadChange parse_payload_change(const std::string& text) {
  sim::TrackingOptions::PayloadChange change;
  if (text.empty()) return change;
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos) {
    throw Error(ErrorCode::usage, "TrackingSettings::payload_change " + text + ": expected T:KG, e.g. 5:1.0");
  }
  const auto number = [&](const std::string& part, const char* what) {
    double value = 0.0;
    if (!whole_number(part, value) || value < 0.0) {
      throw Error(ErrorCode::usage, "TrackingSettings::payload_change " + text + ": " + what +
                                        " must be a number >= 0 (expected T:KG, e.g. 5:1.0)");
    }
    return value;
  };
  change.time = number(text.substr(0, colon), "T");
  change.mass = number(text.substr(colon + 1), "KG");
  return change;
}

sim::AmplitudeSchedule parse_amplitude_schedule(const std::string& text) {
  sim::AmplitudeSchedule schedule;
  if (text.empty()) return schedule;
  const auto fail = [&](const std::string& why) {
    throw Error(ErrorCode::usage, "TrackingSettings::amplitude_schedule " + text + ": " + why +
                                      " (expected T:S,T:S,..., e.g. 0:1,20:1.5,40:1)");
  };
  for (const std::string& part : comma_items(text, "TrackingSettings::amplitude_schedule " + text +
                                                      ": '' is not T:S (expected T:S,T:S,..., e.g. 0:1,20:1.5,40:1)")) {
    const std::size_t colon = part.find(':');
    double start = 0.0, scale = 0.0;
    if (colon == std::string::npos || !whole_number(part.substr(0, colon), start) ||
        !whole_number(part.substr(colon + 1), scale)) {
      fail("'" + part + "' is not T:S");
    }
    if (schedule.starts.empty() ? start != 0.0 : !(start >= schedule.starts.back() + schedule.ramp)) {
      fail(schedule.starts.empty() ? "the first start time must be 0"
                                   : "each start time must come at least the blend's 1 s after the one before");
    }
    if (!(scale > 0.0)) fail("the scales must be > 0");
    schedule.starts.push_back(start);
    schedule.scales.push_back(scale);
  }
  return schedule;
}

AddTrigger parse_add_trigger(const std::string& text) {
  AddTrigger trigger;
  if (text == "always") return trigger;
  const std::size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  double value = -1.0;
  if (colon == std::string::npos || !whole_number(text.substr(colon + 1), value)) value = -1.0;
  if ((kind != "error" && kind != "variance") || !(value >= 0.0)) {
    throw Error(ErrorCode::usage, "TrackingSettings::online_trigger " + text +
                                      ": expected always, error:KAPPA or variance:RATIO (numbers >= 0)");
  }
  trigger.kind = kind == "error" ? AddTrigger::Kind::error : AddTrigger::Kind::variance;
  if (kind == "error") {
    trigger.kappa = value;
  } else {
    trigger.variance_ratio = value;
  }
  return trigger;
}

TrackingPlan plan_tracking(const TrackingSettings& s) {
  check_names(s);
  TrackingPlan t;
  const bool pendulum = s.plant == "pendulum";
  t.joints = pendulum ? 1 : 2;
  t.amplitude = s.amplitude > 0.0 ? s.amplitude : (pendulum ? 0.3 : 1.0);
  t.options = pendulum ? sim::pendulum_tracking(t.amplitude) : sim::planar2_tracking(t.amplitude);
  if (s.duration > 0.0) t.options.duration = s.duration;
  if (s.dt > 0.0) t.options.dt = s.dt;
  t.options.policy = s.policy == "confidence" ? sim::CompensationPolicy::confidence : sim::CompensationPolicy::full;
  t.schedule = s.policy == "schedule";
  if ((t.schedule || s.certificate) && s.model.empty()) {
    throw Error(ErrorCode::usage, std::string(t.schedule ? "TrackingSettings::policy schedule" : "TrackingSettings::certificate") +
                                      " needs TrackingSettings::model");
  }
  if (t.schedule) t.gains = schedule_gains(s, t.options.gains);
  t.options.payload_change = parse_payload_change(s.payload_change);
  t.changes = t.options.payload_change.time >= 0.0;
  t.options.reference.schedule = parse_amplitude_schedule(s.amplitude_schedule);
  t.segment_starts = t.options.reference.schedule.starts;
  parse_online(s.online, t);
  t.online_options.forgetting = s.online_forgetting;
  t.online_options.trigger = parse_add_trigger(s.online_trigger);
  t.local_options.trigger = t.online_options.trigger;
  if ((t.online != OnlineMode::off || t.local_experts) && s.model.empty()) {
    throw Error(ErrorCode::usage, "TrackingSettings::online needs TrackingSettings::model (the model it starts from)");
  }
  if (s.retrain_every > 0.0 && t.online == OnlineMode::off) {
    throw Error(ErrorCode::usage, "TrackingSettings::retrain_every needs TrackingSettings::online");
  }
  if (!s.urdf.empty()) t.options.nominal = urdf_inverse_dynamics(s.urdf, t.joints, s.plant);
  return t;
}

void check_tracking_model(const TrackingSettings& s, const Model& model, TrackingPlan& t) {
  const auto fail = [&](ErrorCode code, const std::string& why) { throw Error(code, s.model + ": " + why); };
  if (model.input_dim() != 3 * t.joints || model.output_dim() != t.joints) {
    fail(ErrorCode::bad_model, "a " + s.plant + " residual model needs " + std::to_string(3 * t.joints) + " inputs and " +
                                   std::to_string(t.joints) + " outputs, this one has " + std::to_string(model.input_dim()) +
                                   " and " + std::to_string(model.output_dim()));
  }
  if ((t.options.policy == sim::CompensationPolicy::confidence || t.schedule) && !model.has_variance()) {
    fail(ErrorCode::bad_model, "TrackingSettings::policy " + s.policy + " needs variances (a model fitted with them)");
  }
  const std::string& acceleration_name = model.input_names[static_cast<std::size_t>(2 * t.joints)];
  const bool desired = s.query == "desired" || (s.query == "auto" && acceleration_name.rfind("ddq_des", 0) == 0);
  t.options.query = desired ? sim::ResidualQuery::desired : sim::ResidualQuery::commanded;
  if (s.certificate && desired) {
    fail(ErrorCode::usage, "TrackingSettings::certificate needs the residual queried at the commanded acceleration "
                           "(the error equation it rests on); this model is queried at the desired one");
  }
  if (s.certificate && !model.error_bound.recorded) {
    fail(ErrorCode::bad_model, "TrackingSettings::certificate needs a model with an error bound (gp-eval records one)");
  }
  if ((t.online != OnlineMode::off || t.local_experts) && desired) {
    fail(ErrorCode::usage, "TrackingSettings::online learns consistent labels (the realised acceleration), "
                           "but this model is queried at the desired acceleration");
  }
  if (t.online == OnlineMode::window && model.sparse()) {
    fail(ErrorCode::usage, std::string("TrackingSettings::online window:C needs an exact or sod model; for a ") +
                               runtime::method_name(model.method) + " model use TrackingSettings::online sparse");
  }
  if (t.online == OnlineMode::sparse && !model.sparse()) {
    fail(ErrorCode::usage, std::string("TrackingSettings::online sparse needs a vfe or fitc model; for a ") +
                               runtime::method_name(model.method) + " model use TrackingSettings::online window:C");
  }
  if (s.retrain_every > 0.0 && t.online != OnlineMode::off && model.basis != BasisFamily::none) {
    fail(ErrorCode::usage, std::string("TrackingSettings::retrain_every refits without a basis; this model has the ") +
                               runtime::basis_family_name(model.basis) + " basis");
  }
}

sim::InverseDynamics urdf_inverse_dynamics(const std::string& path, int joints, const std::string& plant) {
  std::shared_ptr<const dynamics::UrdfChainModel> model = dynamics::UrdfChainModel::from_file(path);
  if (model->dof() != joints) {
    throw Error(ErrorCode::bad_model, path + ": the " + plant + " needs a chain of " + std::to_string(joints) +
                                          " joints, this one has " + std::to_string(model->dof()));
  }
  return [model](const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq) {
    return model->inverse_dynamics(q, dq, ddq);
  };
}

}  // namespace gpcomp::options
