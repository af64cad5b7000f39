// Strict requests (faep/1.1): the params each method accepts, as in schemas/v1 (a test compares the
// two). An unknown field is `invalid_params` naming it, so that a typo is never silently dropped.
#pragma once

#include <set>
#include <string>

#include <nlohmann/json.hpp>

namespace faep::proto {

// The params fields `method` accepts; null for a method this table does not know (the caller
// answers method_not_found).
const std::set<std::string>* knownParams(const std::string& method);
// Throws ProtocolError invalid_params with data.field "params.<name>" for the first unknown field
// of params, also inside `camera`, `exploration_box`, `body_to_camera` and `pose`.
void checkKnownParams(const std::string& method, const nlohmann::json& params);

}  // namespace faep::proto
