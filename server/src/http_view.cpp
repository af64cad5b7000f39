// `faep serve --http` (http_view.h): a SessionObserver that feeds each session's ViewerModel and
// ViewerHub (viewer/) on the thread that owns its planner, at most 30 times a second and at every
// plan; without a watching page it only notes that the pages' copy is stale. A flusher thread pokes
// a session (an empty task) when a change is owed to its pages and no task came to publish it.
#include "faep/server/http_view.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "faep/viewer/viewer_hub.h"
#include "faep/viewer/viewer_model.h"
#include "session_host.h"
#include "session_observer.h"

namespace faep::server {
namespace {

using Clock = std::chrono::steady_clock;

// The viewer side of one session. `mu` is held while the owning thread updates it.
struct Watched {
  std::mutex mu;
  Session* session = nullptr;  // valid until closed() (the flusher reads it under the observer's mutex)
  bool live = false;
  std::unique_ptr<viewer::ViewerModel> model;
  std::shared_ptr<viewer::ViewerHub> hub;
  double range_m = 4.5;
  Box3 dirty = Box3::Empty();  // where the map may have changed since the last publish
  Clock::time_point last_publish{}, last_full{};
  int replans_seen = -1;
  const planner::Trajectory* trajectory_seen = nullptr;
  bool final_sent = false;
  std::string last_live;  // the last "live" message, for the closing one
  Vec3 last_flown = Vec3::Zero();  // the last flown point kept while no page watched
  bool have_flown = false;
  // Read by the flusher without mu.
  std::atomic<bool> stale{true};   // the pages' copy misses changes: the next publish reads the whole map
  std::atomic<bool> owed{false};   // a change was not published (rate limit)
  std::atomic<bool> poked{false};  // an empty task is on its way
};

viewer::ServerOptions withSessionList(viewer::ServerOptions o) {
  o.root_page = "sessions.html";
  return o;
}

constexpr auto kPublishEvery = std::chrono::milliseconds(33);
// A full map diff this often while pages watch: catches changes away from the vehicle (a client
// that sends frames without odometry, a live session's batched hand-over).
constexpr auto kFullDiffEvery = std::chrono::seconds(1);

}  // namespace

struct HttpView::State : SessionObserver {
  explicit State(const viewer::ServerOptions& o) : server(o) {}
  viewer::ViewerServer server;
  std::mutex mu;
  std::map<const Session*, std::shared_ptr<Watched>> watched;
  std::thread flusher;
  std::mutex flush_mu;
  std::condition_variable flush_cv;
  bool stop = false;

  std::shared_ptr<Watched> find(Session& s) {
    std::lock_guard<std::mutex> lock(mu);
    auto& w = watched[&s];
    if (!w) {
      const service::PlanningSession& p = *s.planning;
      w = std::make_shared<Watched>();
      w->session = &s;
      w->live = s.ingest != nullptr;
      viewer::SessionInfo info;
      info.session_id = s.id;
      info.scene = s.mode + " session";
      info.planner = s.planner_name;
      info.limits = p.config().planner.limits;
      info.fov = sensing::FovModel::FromCamera(p.config().camera, p.config().sensing.max_range_m);
      w->range_m = p.config().sensing.max_range_m;
      w->model = std::make_unique<viewer::ViewerModel>(p.map(), info);
      w->hub = std::make_shared<viewer::ViewerHub>(w->model->helloJson(), p.map().voxelCount());
      server.addSession(s.id, w->hub, s.mode + " · " + s.planner_name);
    }
    return w;
  }

  void afterTask(Session& s) override {
    if (!s.planning) return;
    std::shared_ptr<Watched> w = find(s);
    std::lock_guard<std::mutex> lock(w->mu);
    w->poked = false;
    const service::PlanningSession& p = *s.planning;
    // A frame changes the map only within sensor range of the camera, which rides on the vehicle.
    const double r = w->range_m + 1.0;
    w->dirty.expand(p.state().p_W - Vec3::Constant(r));
    w->dirty.expand(p.state().p_W + Vec3::Constant(r));
    if (w->hub->pages() == 0) {
      // Nobody watches: only the flown path is kept (a point every 5 cm), for pages that come later.
      const Vec3& q = p.state().p_W;
      if (!w->have_flown || (q - w->last_flown).norm() > 0.05) {
        viewer::ViewerUpdate u;
        u.flown.push_back({static_cast<float>(p.state().t_s), static_cast<float>(q.x()), static_cast<float>(q.y()),
                           static_cast<float>(q.z())});
        w->hub->push(u);
        w->last_flown = q;
        w->have_flown = true;
      }
      w->stale = true;
      w->owed = false;
      return;
    }
    bool finished = false;
    std::string termination;
    double t_s = 0.0;
    {
      std::lock_guard<std::mutex> shared(s.shared_mu);
      finished = s.finished;
      termination = s.termination;
      t_s = s.last_stamp;
    }
    const auto now = Clock::now();
    const int replans = p.replans();
    const bool new_plan = replans != w->replans_seen;
    const bool event = new_plan || p.trajectory() != w->trajectory_seen || (finished && !w->final_sent) || w->stale;
    if (!event && now - w->last_publish < kPublishEvery) {
      w->owed = true;
      return;
    }
    viewer::LiveNumbers live;
    live.t_s = t_s;
    live.state = p.state();
    live.explored_m3 = p.map().exploredVolumeM3();
    const StageTimes stage_ms = p.timings().latest();
    live.stage_ms = new_plan && replans > 0 ? &stage_ms : nullptr;
    live.replans = replans;
    live.frames = p.framesIntegrated();
    if (finished) live.termination = termination;
    const bool full = w->stale || now - w->last_full >= kFullDiffEvery;
    if (full) w->last_full = now;
    viewer::ViewerUpdate u = w->model->update(p.map(), full ? Box3::Empty() : w->dirty, p.planner(), p.trajectory(), live);
    w->last_live = u.live;
    w->hub->push(u);
    w->dirty = Box3::Empty();
    w->last_publish = now;
    w->replans_seen = replans;
    w->trajectory_seen = p.trajectory();
    w->final_sent = finished;
    w->stale = false;
    w->owed = false;
  }

  void closed(Session& s) override {
    std::shared_ptr<Watched> w;
    {
      std::lock_guard<std::mutex> lock(mu);
      auto it = watched.find(&s);
      if (it == watched.end()) return;
      w = it->second;
      watched.erase(it);
    }
    server.removeSession(s.id);
    std::lock_guard<std::mutex> lock(w->mu);
    if (w->last_live.empty() || w->final_sent) return;
    // The pages still open learn that the session ended.
    nlohmann::json l = nlohmann::json::parse(w->last_live);
    l["termination"] = "session closed";
    viewer::ViewerUpdate u;
    u.live = l.dump();
    w->hub->push(u);
  }

  // Every 100 ms: a session that owes its pages a change (or has stale pages) gets an empty task,
  // after which afterTask publishes.
  void flushLoop() {
    std::unique_lock<std::mutex> lock(flush_mu);
    while (!flush_cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return stop; })) {
      std::lock_guard<std::mutex> guard(mu);
      for (auto& [key, w] : watched) {
        if (w->poked || !(w->owed || (w->stale && w->hub->pages() > 0))) continue;
        w->poked = true;
        if (w->live) w->session->postPlanner([] {});
        else w->session->post([] {});
      }
    }
  }
};

HttpView::HttpView(const viewer::ServerOptions& options) : state_(std::make_shared<State>(withSessionList(options))) {}

HttpView::~HttpView() { stop(); }

bool HttpView::start(std::string* why) {
  if (!state_->server.start(why)) return false;
  state_->flusher = std::thread([s = state_.get()] { s->flushLoop(); });
  return true;
}

void HttpView::stop() {
  {
    std::lock_guard<std::mutex> lock(state_->flush_mu);
    state_->stop = true;
  }
  state_->flush_cv.notify_all();
  if (state_->flusher.joinable()) state_->flusher.join();
  state_->server.stop();
}

uint16_t HttpView::port() const { return state_->server.port(); }

std::string HttpView::url() const {
  const std::string u = state_->server.url();
  return u.substr(0, u.find('?'));
}

std::shared_ptr<SessionObserver> HttpView::observer() const { return state_; }

}  // namespace faep::server
