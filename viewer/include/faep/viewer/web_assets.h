// The viewer page's files (viewer/web/), embedded into the binary at build time.
#pragma once

#include <string>

namespace faep::viewer {

// The content of viewer/web/<name> (e.g. "index.html", "viewer.js"); false when there is none.
bool webAsset(const std::string& name, std::string* content);

}  // namespace faep::viewer
