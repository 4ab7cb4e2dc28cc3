#pragma once
// CommonRoad scenarios as bftsmpc scenarios (docs/commonroad.md). The file is read by
// bftsmpc_commonroad (document.hpp); this turns it into the scenario model:
//  - the scenario frame: origin at the EV's initial position, x along the EV's lanelet there;
//  - the road: the EV's lanelet and its same-direction neighbours as lanes (centre y at the EV),
//    their outer bounds as the EV's lateral limits, every lanelet's bounds as markings/outlines;
//  - every dynamic obstacle (and static obstacle, standing) a TP replaying its recording, with
//    candidates from the lanelet graph (follow, change left/right, one per branch at forks) at the
//    TP's initial speed, and measurement evidence sources reporting on every TP;
//  - the EV from the planning problem's initial state, its reference lane the one whose lanelet
//    route reaches a goal lanelet, its reference speed from the goal; the goal regions.
// The planner's lanes and lateral bounds are straight lines (y = const) in that frame: they hold
// on straight and gently curved roads; the import measures how far the reference lane bends
// away over the run (ImportReport::reference_lane_deviation_m) and says so in the description.
//
// Thread-safety: pure functions.

#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/scenario/scenario.hpp"

namespace bftsmpc::commonroad {
struct Document;
}

namespace bftsmpc::scenario {

/// What the CommonRoad file does not say: planner period and horizon, the EV's footprint and
/// limits, the TP model, the observation noise, the evidence sources (their `tps` are filled in
/// with every TP), the method and planner parameters. Defaults: the paper's T = 0.2 s, N = 8; the
/// EV is CommonRoad's vehicle model 2 (BMW 320i, 4.508 m x 1.610 m); the sources are
/// scenarios/highway_sensors.yaml's camera and radar.
struct CommonRoadImportOptions {
  double step_s = 0.2;
  int horizon_steps = 8;
  double ego_length_m = 4.508;
  double ego_width_m = 1.610;
  Bounds vx_mps{0.0, 40.0};
  Bounds vy_mps{-4.0, 4.0};
  Bounds ax_mps2{-9.0, 5.0};
  Bounds ay_mps2{-4.0, 4.0};
  TpModelSpec tp_model;
  ObservationSpec observation{0.1, 0.1};
  std::vector<EvidenceSource> sources = default_sources();
  bool fusion_time_update = true;
  MethodSpec method;
  PlannerSpec planner;
  /// Candidate paths run at least this far beyond where the TP can get in the run plus a horizon.
  double path_margin_m = 30.0;

  static std::vector<EvidenceSource> default_sources();
};

/// Numbers of the import, for the description and docs/commonroad.md.
struct ImportReport {
  int dynamic_tps = 0;
  int static_tps = 0;
  int obstacles_without_lanelet = 0;  ///< TPs given a single straight "constant_velocity" candidate
  /// Largest |y − y_lane| of the reference lane's route centre line over the EV's reach in the run
  /// (m): how far the straight-lane assumption is off (docs/commonroad.md "Frame").
  double reference_lane_deviation_m = 0.0;
  std::vector<std::string> ignored;  ///< Document::ignored_summary()
};

/// The scenario of a CommonRoad document. `name` names it (the file's stem). Errors: no dynamic or
/// static obstacle (a run needs a TP); the planning problem's initial state outside the options'
/// speed limits; options out of range (step_s <= 0, horizon < 1, no evidence source).
Result<Scenario> import_commonroad(const commonroad::Document& doc, const std::string& name,
                                   const CommonRoadImportOptions& options = {}, ImportReport* report = nullptr);

/// True if `path` names a CommonRoad file (ends in ".xml", any case).
bool is_commonroad_file(const std::string& path);

/// Reads the file (commonroad::read_file) and imports it with the default options; errors are the
/// reader's "FILE:LINE: element: message" lines or the import's, prefixed "FILE: ".
Result<Scenario> load_commonroad_scenario(const std::string& path);

}  // namespace bftsmpc::scenario
