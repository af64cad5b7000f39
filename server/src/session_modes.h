// Lockstep and live: what follows a frame (the policy step, trajectory and status notifications),
// the live planner thread's round and hand-over. Not here: decoding messages, sockets, threads.
#pragma once

#include <memory>

#include "connection.h"
#include "faep/proto/messages.h"
#include "session_host.h"

namespace faep::server {

const char* stateName(const Session& s);

// Worker thread, live mode: the reply to a frame fused into the ingesting map. Planning is the
// planner thread's: the reply has no plan; trajectories and status arrive as notifications.
void afterLiveFrame(Connection& c, const std::shared_ptr<Session>& s, double stamp, const service::FrameUpdate& u,
                    const proto::json& id, bool has_id);
// Planner thread (live): takes over the frames fused so far and publishes the planner's counts.
void handOverLive(const std::shared_ptr<Session>& s);
// Planner thread (live): one round -- the hand-over, then (when exploring) the policy step at the
// live clock and its notifications. Frames keep being fused on the worker meanwhile.
void liveRound(Connection& c, const std::shared_ptr<Session>& s);
// Worker thread, lockstep: after a frame, the policy step at its stamp (when exploring) and the
// replies.
void afterFrame(Connection& c, const std::shared_ptr<Session>& s, double stamp, const service::FrameUpdate& u,
                const proto::json& id, bool has_id);
// Worker thread in lockstep; in live mode the worker or the planner thread, with shared_mu held.
void sendStatus(Connection& c, const std::shared_ptr<Session>& s, double stamp, const service::FrameUpdate* u = nullptr,
                const service::StepResult* r = nullptr);

}  // namespace faep::server
