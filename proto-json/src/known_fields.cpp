// The params each method accepts (known_fields.h), mirrored from schemas/v1.
#include "faep/proto/known_fields.h"

#include <map>

#include "faep/proto/messages.h"

namespace faep::proto {
namespace {

using Fields = std::set<std::string>;

const std::map<std::string, Fields>& table() {
  static const std::map<std::string, Fields> kTable = {
      {"hello", {"protocol", "client", "token"}},
      {"ping", {}},
      {"session.create",
       {"config", "planner", "mode", "exploration_box", "camera", "body_to_camera", "compute_time", "sample_rate_hz",
        "status_interval_s"}},
      {"session.list", {"secrets"}},
      {"session.resume", {"session", "secret"}},
      {"session.close", {"session"}},
      {"explore.start", {"session"}},
      {"explore.stop", {"session"}},
      {"odometry", {"session", "stamp", "position", "velocity", "acceleration", "yaw", "yaw_rate", "trajectory_received"}},
      {"frame.depth", {"session", "stamp", "pose", "encoding", "width", "height", "data"}},
      {"frame.points", {"session", "stamp", "origin", "points"}},
      {"map.get", {"session", "encoding"}},
      {"frontiers.get", {"session"}},
      {"trajectory.current", {"session"}},
      {"stats", {"session"}},
  };
  return kTable;
}

// Nested objects of a request and the fields each accepts (common.json's camera, box, pose;
// odometry's trajectory_received).
const std::map<std::string, Fields>& nested() {
  static const std::map<std::string, Fields> kNested = {
      {"camera", {"width", "height", "fx", "fy", "cx", "cy"}},
      {"exploration_box", {"min", "max"}},
      {"body_to_camera", {"position", "orientation", "rotation"}},
      {"pose", {"position", "orientation", "rotation"}},
      {"trajectory_received", {"id", "stamp"}},
  };
  return kNested;
}

void checkObject(const nlohmann::json& obj, const Fields& known, const std::string& where) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (known.count(it.key())) continue;
    std::string names;
    for (const auto& k : known) names += (names.empty() ? "" : ", ") + k;
    fail(ErrorClass::kInvalidParams,
         where + "." + it.key() + ": unknown field (accepted: " + (names.empty() ? "none" : names) + ")",
         {{"field", where + "." + it.key()}});
  }
}

}  // namespace

const Fields* knownParams(const std::string& method) {
  const auto it = table().find(method);
  return it == table().end() ? nullptr : &it->second;
}

void checkKnownParams(const std::string& method, const nlohmann::json& params) {
  const Fields* known = knownParams(method);
  if (known == nullptr || !params.is_object()) return;
  checkObject(params, *known, "params");
  for (const auto& [name, fields] : nested()) {
    if (!known->count(name) || !params.contains(name) || !params[name].is_object()) continue;
    checkObject(params[name], fields, "params." + name);
  }
}

}  // namespace faep::proto
