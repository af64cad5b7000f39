// The method table (dispatch.h) and the connection-level methods: hello, session.create, .list,
// .resume and server stats. Not here: per-session methods (session_methods.cpp), sockets, threads.
#include "dispatch.h"

#include <chrono>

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
    if (p != proto::kProtocolName)
      proto::fail(ErrorClass::kInvalidParams, "params.protocol: server speaks " + std::string(proto::kProtocolName) + ", not " + p,
                  {{"field", "params.protocol"}});
  }
  if (!c.server().options.token.empty()) {
    const std::string t = proto::has(params, "token") ? proto::getString(params, "params", "token") : "";
    if (!constantTimeEquals(t, c.server().options.token))
      proto::fail(ErrorClass::kUnauthorized, "params.token: missing or wrong", {{"field", "params.token"}});
    c.setAuthenticated();
  }
  c.send({{"id", req.id}, {"result", {{"protocol", proto::kProtocolName}, {"version", c.server().options.server_version}}}});
}

void onCreate(Connection& c, const Request& req) {
  const json& id = req.id;
  const bool has_id = req.has_id;
  json config_json;
  auto s = buildSession(req.params, c.server().options, &config_json);
  {
    std::lock_guard<std::mutex> lock(c.server().mu);
    if (static_cast<int>(c.server().sessions.size()) >= c.server().options.max_sessions)
      proto::fail(ErrorClass::kSessionLimit,
                  "the server already runs " + std::to_string(c.server().sessions.size()) + " sessions (--max-sessions)",
                  {{"max_sessions", c.server().options.max_sessions}});
    do s->id = randomHex128();
    while (c.server().sessions.count(s->id));
    s->secret = randomHex128();
    c.server().sessions[s->id] = s;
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
  c.reply(s, id, has_id,
          {{"session", s->id}, {"secret", s->secret}, {"mode", s->mode}, {"planner", s->planner_name}, {"config", config_json},
           {"map_box", proto::boxToJson(s->planning->map().mapBox())}});
}

// Takes over a detached session (restored after a restart, or left by a vanished connection) with
// the secret session.create returned. A wrong id and a wrong secret get the same answer.
void onResume(Connection& c, const Request& req) {
  const json& id = req.id;
  const bool has_id = req.has_id;
  const std::string sid = proto::getString(req.params, "params", "session");
  const std::string secret = proto::has(req.params, "secret") ? proto::getString(req.params, "params", "secret") : "";
  std::shared_ptr<Session> s;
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
      proto::fail(ErrorClass::kWrongState, "params.session: '" + sid + "' belongs to a live connection",
                  {{"field", "params.session"}});
    }
    s->detached = false;
  }
  s->owner = c.weak_from_this();
  c.sessions().push_back(s);
  c.server().log.log(LogLevel::kInfo, "session.resumed", {{"session", s->id}, {"connection", c.id()}, {"mode", s->mode}});
  auto self = c.shared_from_this();
  s->post([self, s, id, has_id] {
    std::lock_guard<std::mutex> lock(s->shared_mu);
    const int frames = s->ingest ? s->ingest->frames() : s->planning->framesIntegrated();
    const double explored = s->ingest ? s->ingest->exploredVolumeM3() : s->planning->map().exploredVolumeM3();
    self->reply(s, id, has_id,
                {{"session", s->id}, {"resumed", true}, {"state", stateName(*s)}, {"frames", frames},
                 {"last_stamp", s->last_stamp}, {"explored_volume_m3", explored}});
  });
}

void onList(Connection& c, const Request& req) {
  json list = json::array();
  for (const auto& s : c.sessions())
    list.push_back({{"session", s->id}, {"mode", s->mode}, {"planner", s->planner_name},
                    {"state", s->exploring_flag ? "exploring" : "idle"}, {"frames", s->frames.load()},
                    {"replans", s->replans.load()}});
  size_t total;
  {
    std::lock_guard<std::mutex> lock(c.server().mu);
    total = c.server().sessions.size();
  }
  c.send({{"id", req.id}, {"result", {{"sessions", list}, {"server_sessions", total}}}});
}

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
      {"session.create", onCreate}, {"session.list", onList}, {"session.resume", onResume}};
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

void handleMessage(Connection& c, FramedMessage& m) {
  const json& msg = m.msg;
  const json id = msg.contains("id") ? msg["id"] : json();
  const bool has_id = msg.contains("id");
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
    const Request req{msg, method, id, has_id, params, m.attachment};
    if (method == "hello") return onHello(c, req);
    if (!c.server().options.token.empty() && !c.authenticated())
      proto::fail(ErrorClass::kUnauthorized, "send hello with the server's token first");
    const auto conn_method = connectionMethods().find(method);
    if (conn_method != connectionMethods().end()) return conn_method->second(c, req);
    if (method == "stats" && !proto::has(params, "session")) return onServerStats(c, req);
    const auto session_method = sessionMethods().find(method);
    if (session_method == sessionMethods().end())
      proto::fail(ErrorClass::kMethodNotFound, "unknown method '" + method + "'", {{"method", method}});
    auto session = findSession(c, params);
    if (session->recorder) session->recorder->write("in", msg, m.attachment);
    session_method->second(c, session, req);
  } catch (const proto::ProtocolError& e) {
    c.send(errorReply(id, e.error));
  } catch (const std::exception& e) {
    c.send(errorReply(id, proto::makeError(ErrorClass::kInternalError, e.what())));
  }
}

}  // namespace faep::server
