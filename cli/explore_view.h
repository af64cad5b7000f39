// The live viewer and the pacing of a `faep explore` run (--view, --speed, --linger-s).
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "faep/sim/explorer.h"
#include "faep/sim/scene.h"
#include "faep/viewer/viewer_hub.h"
#include "faep/viewer/viewer_model.h"
#include "faep/viewer/viewer_server.h"

namespace faep::cli {

class ExploreViewer {
 public:
  // view_address empty: no server (pacing only). speed: simulated seconds per wall second (0: as
  // fast as possible).
  ExploreViewer(const std::string& view_address, double speed);
  ~ExploreViewer();
  // After explorer.init(): starts the server (throws CommandError when it cannot listen), prints
  // the page's address on stderr and waits until wait_pages pages watch.
  void start(const sim::Scene& scene, const sim::Explorer& explorer, const std::string& planner_label,
             int wait_pages = 0);
  // The explorer's step callback: publishes (at most 30 times a wall second, and every plan) and paces.
  void onStep(const sim::StepView& view);
  // Publishes the final state, serves it for linger_s more seconds, stops the server.
  void finish(const sim::Explorer& explorer, const sim::RunReport& report, double linger_s);
  // The stage timings of every plan with its time (for report.html).
  const std::vector<std::pair<double, StageTimes>>& planStageMs() const { return plan_stage_ms_; }

 private:
  void publish(const service::PlanningSession& session, double t_s, const sim::ProgressSample& progress,
               const std::string& termination);

  std::string address_;
  double speed_;
  std::unique_ptr<viewer::ViewerServer> server_;
  std::unique_ptr<viewer::ViewerModel> model_;
  std::shared_ptr<viewer::ViewerHub> hub_;
  Box3 dirty_ = Box3::Empty();
  double range_m_ = 4.5;
  StageTimes last_plan_ms_;
  bool new_plan_ = false;
  std::chrono::steady_clock::time_point wall0_, last_publish_;
  bool started_ = false;
  std::vector<std::pair<double, StageTimes>> plan_stage_ms_;
};

}  // namespace faep::cli
