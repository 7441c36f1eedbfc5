// gp-sim track's settings the way a user writes them (plant and policy names, "T:KG",
// "window:C", "error:KAPPA"), each with its default, and their parsing into the closed loop's
// typed options (gpcomp/sim/closed_loop.hpp) and the online GP's (gpcomp/runtime/online_gp.hpp).
// Two steps, each checking everything it can:
//   plan_tracking:           the settings alone, before any file is read (but the URDF);
//   check_tracking_model:    the settings against the residual model they will run with.
// Errors name the field (TrackingSettings::online), which with_setting_names turns into a front
// end's spelling. Plain structs; the functions are stateless and thread-safe.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/local_gp.hpp"
#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/sim/closed_loop.hpp"

namespace gpcomp::options {

struct TrackingSettings {
  std::string plant = "pendulum";      // pendulum (1 joint) or planar2 (2)
  std::string model;                   // the residual model's file; empty: the nominal and true controllers only
  std::string urdf;                    // the controller's nominal model; empty: the analytic one
  std::string query = "auto";          // auto, commanded or desired
  std::string policy = "full";         // full, confidence or schedule
  double gain_ceiling = 0.0;           // schedule: the largest kp; 0: 4 x the scenario's kp
  double gain_rate = 600.0;            // schedule: the most kp may rise per second
  bool certificate = false;
  double amplitude = 0.0;              // 0: the scenario's (pendulum 0.3 rad, planar2 1)
  double duration = 0.0;               // [s]; 0: the scenario's
  double dt = 0.0;                     // [s]; 0: the scenario's
  std::string payload_change;          // T:KG; empty: none
  std::string amplitude_schedule;       // T:S,T:S,... (the first T 0); empty: the reference's own scale
  // window:C, sparse, local:NBAR[:MAXPOINTS], or off; window:C or sparse and local:... may be
  // given together, comma-separated (two online controllers on the same run)
  std::string online = "off";
  double retrain_every = 0.0;          // [s]; 0: no retraining controller
  double online_forgetting = 1.0;      // in (0, 1]
  std::string online_trigger = "always";  // always, error:KAPPA or variance:RATIO
};

// What the online GP keeps beside the frozen model: nothing, a window of the newest C points
// (an exact or sod model), or the sparse statistics (a vfe or fitc model).
enum class OnlineMode { off, window, sparse };

struct TrackingPlan {
  int joints = 1;
  double amplitude = 0.0;
  sim::TrackingOptions options;     // query: commanded until check_tracking_model
  bool schedule = false;            // policy schedule: `gains` is the schedule to compare (options.schedule stays off)
  sim::TrackingOptions::GainSchedule gains;
  bool changes = false;             // a payload change
  OnlineMode online = OnlineMode::off;
  runtime::OnlineOptions online_options;  // capacity: the window's C
  bool local_experts = false;             // local:NBAR[:MAXPOINTS]: the local experts' controller
  runtime::LocalOptions local_options;
  std::vector<double> segment_starts;     // the amplitude schedule's start times; empty without one
};

// "T:S,T:S,...": start times [s] from 0, increasing, and scales > 0; "" -> none (empty).
sim::AmplitudeSchedule parse_amplitude_schedule(const std::string& text);

// "T:KG" -> the change; "" -> none (time -1).
sim::TrackingOptions::PayloadChange parse_payload_change(const std::string& text);
// "always", "error:KAPPA", "variance:RATIO" (numbers >= 0).
runtime::AddTrigger parse_add_trigger(const std::string& text);

// Every check of the settings alone; reads settings.urdf (its chain must have the plant's joints).
TrackingPlan plan_tracking(const TrackingSettings& settings);

// The checks against the model (shape, variances, error bound, method, basis); sets
// plan.options.query (auto: desired when the model's acceleration input is named ddq_des*).
// Errors name the model file settings.model.
void check_tracking_model(const TrackingSettings& settings, const runtime::Model& model, TrackingPlan& plan);

// A URDF chain as the controller's nominal inverse dynamics; throws bad_model unless it has
// `joints` joints (`plant` names the plant in the message).
sim::InverseDynamics urdf_inverse_dynamics(const std::string& path, int joints, const std::string& plant);

}  // namespace gpcomp::options
