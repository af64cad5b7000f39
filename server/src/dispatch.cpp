// The method table (dispatch.h) and the connection-level methods: hello, session.create, .list,
// .resume and server stats. Not here: per-session methods (session_methods.cpp), sockets, threads.
#include "dispatch.h"

#include <chrono>

#include "faep/proto/known_fields.h"
#include "faep/proto/version.h"
#include "faep/server/secrets.h"
#include "faep/service/recording.h"
#include "faep/service/snapshot.h"
#include "server_impl.h"
#include "session_factory.h"
#include "session_modes.h"
#include "wire.h"

namespace faep::server {

using proto::ErrorClass;
using proto::json;

namespace {

double unixNowS() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

void onHello(Connection& c, const Request& req) {
  const json& params = req.params;
  if (proto::has(params, "protocol")) {
    const std::string p = proto::getString(params, "params", "protocol");
    if (!proto::isAcceptedProtocol(p))
      proto::fail(ErrorClass::kInvalidParams,
                  "params.protocol: server speaks " + std::string(proto::kProtocolName) + " and " + proto::kProtocolNameV1 +
                      ", not " + p,
                  {{"field", "params.protocol"}, {"accepted", proto::acceptedProtocols()}});
  }
  // The reply speaks the version the client named (faep/1 clients get faep/1).
  const std::string agreed = proto::has(params, "protocol") ? params["protocol"].get<std::string>() : proto::kProtocolName;
  if (!c.server().options.token.empty()) {
    const std::string t = proto::has(params, "token") ? proto::getString(params, "params", "token") : "";
    if (!constantTimeEquals(t, c.server().options.token))
      proto::fail(ErrorClass::kUnauthorized, "params.token: missing or wrong", {{"field", "params.token"}});
    c.setAuthenticated();
  }
  c.send({{"id", req.id}, {"result", {{"protocol", agreed}, {"version", c.server().options.server_version}}}});
}

// Registers s (built by buildSession) for c and answers; on c's strand.
struct CreateRequest {
  json msg, id, params;
  bool has_id = false;
};

void registerSession(Connection& c, const std::shared_ptr<Session>& s, const CreateRequest& req, const json& config_json) {
  c.endCreate();
  {
    std::lock_guard<std::mutex> lock(c.server().mu);
    --c.server().creating;
    if (c.closed()) {  // the client left while its session was built: nobody to own it
      c.server().jobs->post([s] {});  // its map is let go of off the I/O thread
      return;
    }
    do s->id = randomHex128();
    while (c.server().sessions.count(s->id));
    s->secret = randomHex128();
    c.server().sessions[s->id] = s;
  }
  if (c.server().leases) {  // fleet: the new session is this server's (fleet.cpp)
    std::string why;
    if (c.server().leases->acquire(s->id, s->secret, nullptr, &why) != LeaseStore::Acquire::kTaken) {
      {
        std::lock_guard<std::mutex> lock(c.server().mu);
        c.server().sessions.erase(s->id);
      }
      c.send(errorReply(req.id, proto::makeError(ErrorClass::kInternalError,
                                                 "session.create: no lease for " + s->id + " in the state store: " + why)));
      return;
    }
    s->leases = c.server().leases;
  }
  s->owner = c.weak_from_this();
  if (!c.server().options.state_dir.empty()) {
    s->snapshot_path = service::snapshotPath(c.server().options.state_dir, s->id);
    s->snapshot_interval_s = c.server().options.snapshot_interval_s;
    s->dirty = true;
  }
  if (!c.server().options.record_dir.empty()) {
    s->recorder = std::make_unique<Recorder>(service::recordingPath(c.server().options.record_dir, s->id), s->id, unixNowS());
    s->recorder->write("in", req.msg, "");
  }
  c.sessions().push_back(s);
  c.server().watchFailures(s);
  s->startWorker();
  if (s->ingest) s->startPlanner();
  c.server().log.log(LogLevel::kInfo, "session.created",
                     {{"session", s->id}, {"connection", c.id()}, {"mode", s->mode}, {"planner", s->planner_name}});
  c.reply(s, req.id, req.has_id,
          {{"session", s->id}, {"secret", s->secret}, {"mode", s->mode}, {"planner", s->planner_name}, {"config", config_json},
           {"map_box", proto::boxToJson(s->planning->map().mapBox())},
           {"frame", s->frame_spec}});
}

// The params' checks and the limit first (a refused request allocates nothing), then the session
// (its map may take a while and hundreds of MB) is built on a background thread and registered
// back on the connection's strand.
void onCreate(Connection& c, const Request& req) {
  SessionRecipe recipe = checkSession(req.params, c.server().options);  // typed errors first, cheaply
  const int quota = c.server().options.max_sessions_per_connection;
  if (quota > 0 && c.sessionCount() >= quota)
    proto::fail(ErrorClass::kSessionLimit,
                "this connection already holds " + std::to_string(c.sessionCount()) +
                    " sessions (--max-sessions-per-connection)",
                {{"max_sessions_per_connection", quota}});
  {
    std::lock_guard<std::mutex> lock(c.server().mu);
    const size_t n = c.server().sessions.size() + static_cast<size_t>(c.server().creating);
    if (static_cast<int>(n) >= c.server().options.max_sessions)
      proto::fail(ErrorClass::kSessionLimit,
                  "the server already runs " + std::to_string(n) + " sessions (--max-sessions)",
                  {{"max_sessions", c.server().options.max_sessions}});
    ++c.server().creating;
  }
  c.beginCreate();
  auto conn = c.shared_from_this();
  CreateRequest held{req.msg, req.id, req.params, req.has_id};
  c.server().jobs->post([conn, held, recipe = std::move(recipe)]() mutable {
    std::shared_ptr<Session> s;
    try {
      s = buildSession(recipe);
    } catch (const proto::ProtocolError& e) {
      {
        std::lock_guard<std::mutex> lock(conn->server().mu);
        --conn->server().creating;
      }
      conn->post([conn] { conn->endCreate(); });
      conn->send(errorReply(held.id, e.error));
      return;
    } catch (const std::exception& e) {  // e.g. bad_alloc for a map the machine cannot hold
      {
        std::lock_guard<std::mutex> lock(conn->server().mu);
        --conn->server().creating;
      }
      conn->post([conn] { conn->endCreate(); });
      conn->send(errorReply(held.id, proto::makeError(ErrorClass::kInternalError, e.what())));
      return;
    }
    const json config_json = recipe.config_json;
    conn->post([conn, s, held, config_json] { registerSession(*conn, s, held, config_json); });
  });
}

// c takes over s: answer with where the server's copy ends (msg: the request, for the recording).
void attachResumed(Connection& c, const std::shared_ptr<Session>& s, const json& id, bool has_id, const json& msg) {
  s->owner = c.weak_from_this();
  if (s->recorder) s->recorder->write("in", msg, "");  // its reply is recorded: so is the request
  c.sessions().push_back(s);
  c.server().log.log(LogLevel::kInfo, "session.resumed", {{"session", s->id}, {"connection", c.id()}, {"mode", s->mode}});
  auto self = c.shared_from_this();
  s->post([self, s, id, has_id] {
    std::lock_guard<std::mutex> lock(s->shared_mu);
    const int frames = s->ingest ? s->ingest->frames() : s->planning->framesIntegrated();
    const double explored = s->ingest ? s->ingest->exploredVolumeM3() : s->planning->map().exploredVolumeM3();
    self->reply(s, id, has_id,
                {{"session", s->id}, {"resumed", true}, {"state", stateName(*s)}, {"frames", frames},
                 {"last_stamp", s->last_stamp}, {"explored_volume_m3", explored}, {"frame", s->frame_spec}});
  });
}

// A session of this server's table, taken with its secret (throws the documented errors): a
// detached one, or (faep/1.1) one a live connection holds, which is a connection the client lost
// (half-open): that connection forgets it.
void resumeLocal(Connection& c, const std::string& sid, const std::string& secret, const json& id, bool has_id,
                 const json& msg) {
  std::shared_ptr<Session> s;
  std::shared_ptr<Connection> previous;
  {
    std::lock_guard<std::mutex> lock(c.server().mu);
    auto it = c.server().sessions.find(sid);
    if (it != c.server().sessions.end() && !it->second->secret.empty() && constantTimeEquals(secret, it->second->secret))
      s = it->second;
    if (!s)
      proto::fail(ErrorClass::kSessionNotFound,
                  "params.session, params.secret: no session of yours with this id and secret on this server",
                  {{"field", "params.session"}});
    if (!s->detached) {
      for (const auto& own : c.sessions())
        if (own == s) proto::fail(ErrorClass::kWrongState, "params.session: '" + sid + "' is already this connection's",
                                  {{"field", "params.session"}});
      previous = s->owner.lock();
    }
    s->detached = false;
    s->owner = c.weak_from_this();
  }
  if (previous) {
    previous->forgetSession(s);
    c.server().log.log(LogLevel::kInfo, "session.taken_over", {{"session", s->id}, {"connection", c.id()}, {"from", previous->id()}});
  }
  attachResumed(c, s, id, has_id, msg);
}

// Takes over a session (restored after a restart, left by a vanished connection, or held by a
// half-open one) with the secret session.create returned. A wrong id and a wrong secret get the
// same answer. Servers sharing the state dir (fleet.cpp) take the lease and may read the snapshot
// file: on a background thread, never on the I/O thread.
void onResume(Connection& c, const Request& req) {
  const json id = req.id;
  const bool has_id = req.has_id;
  const json msg = req.msg;
  const std::string sid = proto::getString(req.params, "params", "session");
  const std::string secret = proto::has(req.params, "secret") ? proto::getString(req.params, "params", "secret") : "";
  if (!c.server().leases) return resumeLocal(c, sid, secret, id, has_id, msg);
  auto conn = c.shared_from_this();
  c.server().jobs->post([conn, sid, secret, id, has_id, msg] {
    std::shared_ptr<Session> s;
    bool attached = false;
    try {
      s = conn->server().claimForResume(sid, secret, &attached);
    } catch (const proto::ProtocolError& e) {
      conn->send(errorReply(id, e.error));
      return;
    } catch (const std::exception& e) {
      conn->send(errorReply(id, proto::makeError(ErrorClass::kInternalError, std::string("session.resume: ") + e.what())));
      return;
    }
    conn->post([conn, s, attached, sid, secret, id, has_id, msg] {
      if (attached) return attachResumed(*conn, s, id, has_id, msg);
      try {
        resumeLocal(*conn, sid, secret, id, has_id, msg);  // held by a (half-open) connection here
      } catch (const proto::ProtocolError& e) {
        conn->send(errorReply(id, e.error));
      }
    });
  });
}

void onList(Connection& c, const Request& req) {
  json list = json::array();
  for (const auto& s : c.sessions())
    list.push_back({{"session", s->id}, {"mode", s->mode}, {"planner", s->planner_name},
                    {"state", s->exploring_flag ? "exploring" : "idle"}, {"frames", s->frames.load()},
                    {"replans", s->replans.load()}});
  size_t total;
  // faep/1.1: the detached sessions whose secret the client names (params.secrets), which
  // session.resume takes over; nothing is revealed about sessions that are not the client's.
  std::vector<std::string> secrets;
  if (proto::has(req.params, "secrets")) {
    const json& a = req.params["secrets"];
    if (!a.is_array() || a.size() > 64)
      proto::fail(ErrorClass::kInvalidParams, "params.secrets: expected an array of at most 64 secrets", {{"field", "params.secrets"}});
    for (size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string())
        proto::fail(ErrorClass::kInvalidParams, "params.secrets[" + std::to_string(i) + "]: expected a string", {{"field", "params.secrets"}});
      secrets.push_back(a[i].get<std::string>());
    }
  }
  auto named = [&](const std::string& secret) {
    bool hit = false;
    for (const auto& x : secrets) hit = (!secret.empty() && constantTimeEquals(x, secret)) || hit;
    return hit;
  };
  json detached = json::array();
  {
    std::lock_guard<std::mutex> lock(c.server().mu);
    total = c.server().sessions.size();
    const auto now = std::chrono::steady_clock::now();
    for (const auto& [sid, s] : c.server().sessions)
      if (s->detached && named(s->secret))
        detached.push_back({{"session", sid}, {"mode", s->mode}, {"planner", s->planner_name},
                            {"frames", s->frames.load()},
                            {"detached_s", std::chrono::duration<double>(now - s->detached_since).count()}});
  }
  c.send({{"id", req.id}, {"result", {{"sessions", list}, {"detached", detached}, {"server_sessions", total}}}});
}

// faep/1.1: a round trip that touches no session (liveness, latency).
void onPing(Connection& c, const Request& req) { c.send({{"id", req.id}, {"result", {{"pong", true}}}}); }

void onServerStats(Connection& c, const Request& req) {
  size_t sessions, connections;
  {
    std::lock_guard<std::mutex> lock(c.server().mu);
    sessions = c.server().sessions.size();
    connections = c.server().connections.size();
  }
  const double up = std::chrono::duration<double>(std::chrono::steady_clock::now() - c.server().started).count();
  c.send({{"id", req.id},
          {"result",
           {{"uptime_s", up}, {"sessions", sessions}, {"connections", connections}, {"dropped_notifications", c.dropped()},
            {"dropped_notifications_total", c.server().dropped_total.load()}, {"restored_sessions", c.server().restored}}}});
}

using ConnectionMethod = void (*)(Connection& c, const Request& req);

// Methods that need no session (hello is also the only one allowed before authentication).
const std::map<std::string, ConnectionMethod>& connectionMethods() {
  static const std::map<std::string, ConnectionMethod> kMethods = {
      {"session.create", onCreate}, {"session.list", onList}, {"session.resume", onResume}, {"ping", onPing}};
  return kMethods;
}

std::shared_ptr<Session> findSession(Connection& c, const json& params) {
  const std::string sid = proto::getString(params, "params", "session");
  for (const auto& s : c.sessions())
    if (s->id == sid) return s;
  proto::fail(ErrorClass::kSessionNotFound, "params.session: no session '" + sid + "' on this connection",
              {{"field", "params.session"}});
}

}  // namespace

bool handleMessage(Connection& c, FramedMessage& m, std::string* refused_class) {
  const json& msg = m.msg;
  const json id = msg.contains("id") ? msg["id"] : json();
  const bool has_id = msg.contains("id");
  // An error caused by a notification (no id to tie it to) names its method and stamp (faep/1.1).
  auto tagged = [&](proto::Error e) {
    if (has_id || !msg.contains("method")) return e;
    if (!e.data.is_object()) e.data = json::object();
    e.data["method"] = msg["method"];
    if (msg.contains("params") && msg["params"].is_object() && msg["params"].contains("stamp")) e.data["stamp"] = msg["params"]["stamp"];
    return e;
  };
  std::shared_ptr<Session> session;  // the message's, once known (its bytes count in its stats)
  auto sendError = [&](const proto::Error& e) {
    json reply = errorReply(id, tagged(e));
    if (session) session->bytes_out += reply.dump(-1, ' ', false, json::error_handler_t::replace).size() + 1;
    c.send(std::move(reply));
  };
  try {
    if (has_id && !(id.is_number_integer() || id.is_string()))
      proto::fail(ErrorClass::kInvalidRequest, "id must be an integer or a string", {{"field", "id"}});
    if (!msg.contains("method") || !msg["method"].is_string())
      proto::fail(ErrorClass::kInvalidRequest, "method: missing or not a string", {{"field", "method"}});
    const std::string method = msg["method"].get<std::string>();
    const json params = msg.contains("params") ? msg["params"] : json::object();
    if (!params.is_object())
      proto::fail(ErrorClass::kInvalidParams, std::string("params: expected an object, got ") + params.type_name(),
                  {{"field", "params"}});
    proto::checkKnownParams(method, params);  // faep/1.1: an unknown field is an error naming it
    const Request req{msg, method, id, has_id, params, m.attachment};
    if (method == "hello") {
      onHello(c, req);
      return true;
    }
    if (!c.server().options.token.empty() && !c.authenticated())
      proto::fail(ErrorClass::kUnauthorized, "send hello with the server's token first");
    const auto conn_method = connectionMethods().find(method);
    if (conn_method != connectionMethods().end()) {
      conn_method->second(c, req);
      return true;
    }
    if (method == "stats" && !proto::has(params, "session")) {
      onServerStats(c, req);
      return true;
    }
    const auto session_method = sessionMethods().find(method);
    if (session_method == sessionMethods().end())
      proto::fail(ErrorClass::kMethodNotFound, "unknown method '" + method + "'", {{"method", method}});
    session = findSession(c, params);
    session->bytes_in += m.line_bytes + 1 + m.attachment.size();
    if (session->recorder) session->recorder->write("in", msg, m.attachment);
    // What this message posts counts against the connection's incoming budget until it has run.
    Session::chargeNextPost(m.line_bytes + m.attachment.size());
    session_method->second(c, session, req);
    Session::chargeNextPost(0);
    return true;
  } catch (const proto::ProtocolError& e) {
    Session::chargeNextPost(0);
    sendError(e.error);
    *refused_class = proto::errorClassName(e.error.cls);
  } catch (const std::exception& e) {
    Session::chargeNextPost(0);
    sendError(proto::makeError(ErrorClass::kInternalError, e.what()));
    *refused_class = "internal_error";
  }
  return false;
}

}  // namespace faep::server
