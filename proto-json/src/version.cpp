// Protocol identity (see version.h).
#include "faep/proto/version.h"

namespace faep::proto {

std::vector<std::string> acceptedProtocols() { return {kProtocolName, kProtocolNameV1}; }

bool isAcceptedProtocol(const std::string& name) {
  for (const auto& p : acceptedProtocols())
    if (p == name) return true;
  return false;
}

}  // namespace faep::proto
