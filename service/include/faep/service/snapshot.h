// A session's snapshot file (crash-safe server sessions): one header line with the session's state
// and policy, then the map blob (map_snapshot.h); written atomically, read back for a restore.
// Not here: what a session is made of (the server rebuilds it from create_params) and the sockets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "faep/map/occupancy_map.h"
#include "faep/service/planning_session.h"

namespace faep::service {

// Everything a snapshot keeps besides the map.
struct SessionSnapshot {
  std::string session;             // the session id
  std::string secret;              // what session.resume must present (session.create returned it)
  std::string create_params_json;  // session.create's params (JSON text): a restore rebuilds the session from them
  bool exploring = false;
  bool finished = false;
  std::string termination, termination_detail;
  int64_t next_traj_id = 1;
  double next_status_stamp = 0.0;
  double last_stamp = 0.0;
  bool have_odom = false;
  PolicySnapshot policy;
};

// The file of a session in the state folder: <state_dir>/session-<id>.snap.
std::string snapshotPath(const std::string& state_dir, const std::string& session);
// The session id of a snapshot file (the inverse of snapshotPath); "" when the name is not one.
std::string sessionOfSnapshotPath(const std::string& path);

// Writes path atomically (a temporary file beside it, fsync, rename, fsync the folder).
bool writeSnapshot(const std::string& path, const SessionSnapshot& snapshot, const map::OccupancyMap& map,
                   std::string* why);
// Reads a snapshot file; false with why ("no header line", "not a session snapshot", a missing or
// mistyped field) when it is not one.
bool readSnapshot(const std::string& path, SessionSnapshot* snapshot, std::string* map_blob, std::string* why);

// Creates state_dir when missing (false with why), removes the temporary files of snapshots a crash
// cut short (untouched for 5 min: younger ones may be writes in progress), and lists the session
// snapshots in it, sorted by name.
bool listSnapshots(const std::string& state_dir, std::vector<std::string>* files, std::string* why);

}  // namespace faep::service
