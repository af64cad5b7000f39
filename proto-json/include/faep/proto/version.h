// Protocol identity shared by the server, the clients and the CLI.
#pragma once

namespace faep::proto {

// The protocol name carried by `hello` messages.
constexpr const char* kProtocolName = "faep/1";

}  // namespace faep::proto
