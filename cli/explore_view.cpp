// Live viewer of `faep explore`: the explorer's step callback feeds a ViewerModel and paces the run.
#include "explore_view.h"

#include <cstdio>
#include <thread>

#include "commands.h"
#include "faep/service/planning_session.h"

namespace faep::cli {

ExploreViewer::ExploreViewer(const std::string& view_address, double speed) : address_(view_address), speed_(speed) {}

ExploreViewer::~ExploreViewer() {
  if (server_) server_->stop();
}

void ExploreViewer::start(const sim::Scene& scene, const sim::Explorer& explorer, const std::string& planner_label,
                          int wait_pages) {
  started_ = true;
  wall0_ = last_publish_ = std::chrono::steady_clock::now();
  if (address_.empty()) return;
  viewer::ServerOptions options;
  std::string why;
  if (!viewer::parseAddress(address_, &options.address, &options.port, &why)) throw CommandError(why);
  const service::PlanningSession& session = explorer.session();
  viewer::SessionInfo info;
  info.session_id = "explore";
  info.scene = scene.name;
  info.planner = planner_label;
  info.limits = session.config().planner.limits;
  info.fov = sensing::FovModel::FromCamera(session.config().camera, session.config().sensing.max_range_m);
  range_m_ = session.config().sensing.max_range_m;
  model_ = std::make_unique<viewer::ViewerModel>(session.map(), info);
  hub_ = std::make_shared<viewer::ViewerHub>(model_->helloJson(), session.map().voxelCount());
  server_ = std::make_unique<viewer::ViewerServer>(options);
  if (!server_->start(&why)) throw CommandError(why);
  server_->addSession(info.session_id, hub_);
  std::fprintf(stderr, "viewer: %s\n", server_->url().c_str());
  if (wait_pages > 0) std::fprintf(stderr, "viewer: waiting for %d page(s) to connect\n", wait_pages);
  std::fflush(stderr);
  while (hub_->pages() < wait_pages) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  wall0_ = last_publish_ = std::chrono::steady_clock::now();
}

void ExploreViewer::publish(const service::PlanningSession& session, double t_s, const sim::ProgressSample& progress,
                            const std::string& termination) {
  viewer::LiveNumbers live;
  live.t_s = t_s;
  live.state = session.state();
  live.explored_m3 = session.map().exploredVolumeM3();
  live.coverage = progress.coverage_ratio;
  live.stage_ms = new_plan_ ? &last_plan_ms_ : nullptr;
  live.replans = session.replans();
  live.frames = session.framesIntegrated();
  live.termination = termination;
  hub_->push(model_->update(session.map(), dirty_, session.planner(), session.trajectory(), live));
  dirty_ = Box3::Empty();
  new_plan_ = false;
}

void ExploreViewer::onStep(const sim::StepView& v) {
  const auto now = std::chrono::steady_clock::now();
  if (v.step.planned) plan_stage_ms_.emplace_back(v.t_s, v.step.plan.stage_ms);
  if (model_) {
    // A frame changes the map only within sensor range of the camera.
    const Vec3 c = v.T_W_C.translation();
    const double r = range_m_ + 2 * v.session.map().resolution();
    dirty_.expand(c - Vec3::Constant(r));
    dirty_.expand(c + Vec3::Constant(r));
    if (v.step.planned) {
      last_plan_ms_ = v.step.plan.stage_ms;
      new_plan_ = true;
    }
    if (v.step.planned || now - last_publish_ >= std::chrono::milliseconds(33)) {
      publish(v.session, v.t_s, v.progress, "");
      last_publish_ = now;
    }
  }
  if (speed_ > 0) std::this_thread::sleep_until(wall0_ + std::chrono::duration<double>(v.t_s / speed_));
}

void ExploreViewer::finish(const sim::Explorer& explorer, const sim::RunReport& report, double linger_s) {
  if (!model_ || !started_) return;
  sim::ProgressSample p;
  p.coverage_ratio = report.coverage_ratio;
  publish(explorer.session(), report.exploration_time_s, p, report.termination);
  if (linger_s > 0) {
    std::fprintf(stderr, "viewer: run finished; serving the final state at %s for %.0f s (Ctrl-C to stop)\n",
                 server_->url().c_str(), linger_s);
    std::this_thread::sleep_for(std::chrono::duration<double>(linger_s));
  }
  server_->stop();
  std::fprintf(stderr, "viewer: %d page(s) served, %.2f MB sent\n", hub_->pagesServed(), hub_->bytesSent() / 1e6);
}

}  // namespace faep::cli
