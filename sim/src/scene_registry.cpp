// Names of the built-in procedural scenes.
#include "faep/sim/scene.h"

namespace faep::sim {

std::vector<std::string> builtinSceneNames() { return {"office", "outdoor", "maze", "city"}; }

}  // namespace faep::sim
