// Lockstep and live mode (session_modes.h): frame replies, the policy step, the live rounds and the
// trajectory / status notifications. Not here: message decoding (dispatch), sockets, threads.
#include "session_modes.h"

#include <chrono>

#include "faep/proto/ranges.h"
#include "faep/proto/tour_json.h"
#include "server_impl.h"
#include "wire.h"

namespace faep::server {

using proto::ErrorClass;
using proto::json;

namespace {

// The exploration of s ended with r's termination (callers hold what guards these fields; the
// caller's thread owns s->planning). Logged as session.finished with the session's figures.
void markFinished(Connection& c, Session* s, const service::StepResult& r, double stamp) {
  s->finished = true;
  s->exploring = false;
  s->exploring_flag = false;
  s->termination = r.termination;
  s->termination_detail = r.termination_detail;
  const service::PolicySnapshot p = s->planning->policySnapshot();
  proto::json f = Server::Impl::sessionFigures(*s);
  f["stamp"] = stamp;
  f["termination"] = r.termination;
  f["termination_detail"] = r.termination_detail;
  f["explored_volume_m3"] = s->planning->map().exploredVolumeM3();
  f["plan_failures"] = p.plan_failures;
  f["late_plans"] = p.late_plans;
  c.server().log.log(LogLevel::kInfo, "session.finished", f);
}

// The output cap (PROTOCOL.md, "Ranges"): a plan whose samples would exceed it is not sent; the
// typed error (invalid_params on params.sample_rate_hz) is returned instead.
bool samplesFit(const Session& s, const planner::Trajectory& traj, proto::Error* error) {
  try {
    proto::checkTrajectorySamples(traj.durationS(), s.sample_rate_hz);
    return true;
  } catch (const proto::ProtocolError& e) {
    *error = e.error;
    error->data["session"] = s.id;
    return false;
  }
}

}  // namespace

const char* stateName(const Session& s) {
  if (s.finished) return "finished";
  return s.exploring ? "exploring" : "idle";
}

void afterLiveFrame(Connection& c, const std::shared_ptr<Session>& s, double stamp, const service::FrameUpdate& u,
                    const json& id, bool has_id) {
  if (!u.ok) {
    c.send(errorReply(id, proto::makeError(ErrorClass::kBadFrame, u.message)), "", false, s);
    return;
  }
  ++s->frames;
  s->dirty = true;
  json result;
  {
    std::lock_guard<std::mutex> lock(s->shared_mu);
    s->last_stamp = stamp;
    result = {{"stamp", stamp}, {"explored_volume_m3", u.explored_volume_m3}, {"frontier_count", s->planner_frontiers},
              {"rays_cast", u.rays_cast}, {"stage_ms", proto::stageTimesToJson(u.stage_ms)}, {"plan", nullptr},
              {"termination", s->finished ? json(s->termination) : json()}};
  }
  auto self = c.shared_from_this();
  s->requestRound([self, s] { liveRound(*self, s); });
  c.reply(s, id, has_id, result);
}

void handOverLive(const std::shared_ptr<Session>& s) {
  const service::LiveIngest::HandOver h = s->ingest->handOver(s->planning.get());
  if (h.frames == 0) return;
  std::lock_guard<std::mutex> lock(s->shared_mu);
  s->planner_frontiers = s->planning->planner().frontierCount();
  s->planner_frames = s->planning->framesIntegrated();
}

// The live clock (shared_mu held): the last odometry stamp plus the wall time since it arrived.
static double liveClock(const Session& s) {
  return s.odom.t_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - s.odom_wall).count();
}

void liveRound(Connection& c, const std::shared_ptr<Session>& s) {
  handOverLive(s);
  service::PlanningSession& p = *s->planning;
  double stamp = 0.0, t = 0.0;
  {
    std::lock_guard<std::mutex> lock(s->shared_mu);
    if (!s->exploring || s->finished || !s->have_odom) return;  // no plan before the first odometry
    stamp = t = s->last_stamp;
    if (s->have_odom) {
      planner::VehicleState st = s->odom;
      st.t_s = t = liveClock(*s);
      p.setState(st);
    }
    p.setDeliveryS(s->delivery->deliveryS());  // what the vehicle's reports call for
  }
  service::StepResult r = p.step(t);
  bool ok = r.planned && r.plan.status == planner::PlanStatus::kOk;
  // The notification is built first (the samples of a long trajectory take a while on a busy
  // host), so that the delivery check below sees the clock at which it is really sent.
  proto::Error too_big;
  const bool fits = !ok || samplesFit(*s, *r.plan.trajectory, &too_big);
  json tp;
  if (ok && fits) {
    tp = proto::trajectoryToJson(*r.plan.trajectory, 0, r.activation_s, s->sample_rate_hz);
    tp["session"] = s->id;
    if (const planner::PlanView* pv = p.planner().lastPlanView()) tp["tour"] = proto::tourToJson(*pv);
  }
  if (ok) {
    // Sent only while at least half the delivery time is left before its activation on the live
    // clock (the rest went to planning or waiting for the CPU): else it is late, never sent.
    double now = 0.0;
    {
      std::lock_guard<std::mutex> lock(s->shared_mu);
      now = liveClock(*s);
    }
    if (r.activation_s < now + 0.5 * p.config().delivery_s && p.withdrawPending()) {
      ok = false;
      r.dropped_late = true;
      r.plan.status = planner::PlanStatus::kLate;
      r.plan.message = "dropped: activation " + std::to_string(r.activation_s) + " s too near the live clock " +
                       std::to_string(now) + " s to reach the vehicle";
      r.plan.trajectory.reset();
    }
  }
  {
    std::lock_guard<std::mutex> lock(s->shared_mu);
    s->policy = p.policySnapshot();
    s->planner_frontiers = p.planner().frontierCount();
    s->dirty = true;
    if (ok) {
      const int64_t tid = s->next_traj_id++;
      s->delivery->sent(tid, liveClock(*s), r.activation_s);
      if (fits) {
        tp["id"] = tid;
        s->last_trajectory = tp;
      }
    }
  }
  // Only this thread sends the session's trajectories, so their order holds.
  if (ok && !fits) {
    c.send(errorReply(nullptr, too_big), "", false, s);
  } else if (ok) {
    ++s->replans;
    c.send({{"method", "trajectory"}, {"params", tp}}, "", false, s);
  }
  std::lock_guard<std::mutex> lock(s->shared_mu);
  if (!r.termination.empty()) {
    markFinished(c, s.get(), r, stamp);
  }
  if (r.planned || !r.termination.empty() || stamp >= s->next_status_stamp) sendStatus(c, s, stamp, nullptr, &r);
}

void afterFrame(Connection& c, const std::shared_ptr<Session>& s, double stamp, const service::FrameUpdate& u, const json& id,
                bool has_id) {
  if (!u.ok) {
    c.send(errorReply(id, proto::makeError(ErrorClass::kBadFrame, u.message)), "", false, s);
    return;
  }
  ++s->frames;
  s->last_stamp = stamp;
  s->dirty = true;
  json result = {{"stamp", stamp}, {"explored_volume_m3", u.explored_volume_m3}, {"frontier_count", u.frontier_count},
                 {"rays_cast", u.rays_cast}, {"stage_ms", proto::stageTimesToJson(u.stage_ms)}, {"plan", nullptr},
                 {"termination", nullptr}};
  // No plan before the first odometry: the planner would start from a state nobody sent.
  if (s->exploring && !s->finished && s->have_odom) {
    const service::StepResult r = s->planning->step(stamp);
    if (r.planned) {
      json plan = {{"status", planner::toString(r.plan.status)}, {"message", r.plan.message},
                   {"stage_ms", proto::stageTimesToJson(r.plan.stage_ms)}, {"trajectory_id", nullptr}};
      proto::Error too_big;
      if (r.plan.status == planner::PlanStatus::kOk && !samplesFit(*s, *r.plan.trajectory, &too_big)) {
        c.send(errorReply(id, too_big), "", false, s);
        return;
      }
      if (r.plan.status == planner::PlanStatus::kOk) {
        ++s->replans;
        const int64_t tid = s->next_traj_id++;
        json tp = proto::trajectoryToJson(*r.plan.trajectory, tid, r.activation_s, s->sample_rate_hz);
        tp["session"] = s->id;
        if (const planner::PlanView* pv = s->planning->planner().lastPlanView()) tp["tour"] = proto::tourToJson(*pv);
        s->last_trajectory = tp;
        c.send({{"method", "trajectory"}, {"params", tp}}, "", false, s);
        plan["trajectory_id"] = tid;
        plan["activation_stamp"] = r.activation_s;
      }
      result["plan"] = plan;
    }
    if (!r.termination.empty()) {
      markFinished(c, s.get(), r, stamp);
      result["termination"] = r.termination;
    }
    if (r.planned || !r.termination.empty() || stamp >= s->next_status_stamp) sendStatus(c, s, stamp, &u, &r);
  }
  c.reply(s, id, has_id, result);
}

void sendStatus(Connection& c, const std::shared_ptr<Session>& s, double stamp, const service::FrameUpdate* u,
                const service::StepResult* r) {
  s->next_status_stamp = stamp + s->status_interval_s;
  double explored_m3 = 0.0;
  int frontiers = 0, frames = 0, replans = 0, failures = 0;
  if (s->ingest) {
    // Live: the ingesting map's frames and volume; the planner's numbers as of its last round.
    explored_m3 = s->ingest->exploredVolumeM3();
    frames = s->ingest->frames();
    frontiers = s->planner_frontiers;
    replans = s->policy.replans;
    failures = s->policy.plan_failures;
  } else {
    const auto& p = *s->planning;
    explored_m3 = p.map().exploredVolumeM3();
    frames = p.framesIntegrated();
    frontiers = p.planner().frontierCount();
    replans = p.replans();
    failures = p.planFailures();
  }
  json st = {{"session", s->id},
             {"stamp", stamp},
             {"state", stateName(*s)},
             {"explored_volume_m3", explored_m3},
             {"frontier_count", frontiers},
             {"frames", frames},
             {"replans", replans},
             {"plan_failures", failures},
             {"stage_ms", r && r->planned ? proto::stageTimesToJson(r->plan.stage_ms) : json::object()},
             {"termination", s->finished ? json(s->termination) : json()},
             {"termination_detail", s->finished ? json(s->termination_detail) : json()}};
  if (s->ingest) st["planner_frames"] = s->planner_frames;
  // Status is droppable: a newer one follows.
  c.send({{"method", "status"}, {"params", st}}, "", !s->finished, s);
}

}  // namespace faep::server
