// Protocol identity shared by the server, the clients and the CLI: faep/1.1, and the faep/1 it
// extends (additive only; the version a client names in hello is the one its replies speak).
#pragma once

#include <string>
#include <vector>

namespace faep::proto {

// The protocol name the server greets with and the clients of this tree send.
constexpr const char* kProtocolName = "faep/1.1";
// The first version: every faep/1 message is still understood and answered as before.
constexpr const char* kProtocolNameV1 = "faep/1";

// Every protocol name a client may send in hello (newest first).
std::vector<std::string> acceptedProtocols();
bool isAcceptedProtocol(const std::string& name);

}  // namespace faep::proto
