// Reading untrusted faep/1 lines: a JSON parse bounded in nesting depth (checked by a pre-scan
// before anything is built, so no recursive copy or dump can meet a deep value) and the request
// ids that may be echoed back (PROTOCOL.md, "Messages").
#pragma once

#include <cstddef>
#include <string>

#include "faep/proto/messages.h"

namespace faep::proto {

// Deepest nesting of arrays and objects a message may have (the message object itself is 1).
constexpr int kMaxJsonDepth = 64;
// Longest string id that is echoed in replies (bytes); a longer id is invalid_request.
constexpr size_t kMaxIdBytes = 128;

// The nesting depth of `text` as JSON (brackets outside strings), stopping once it passes `limit`
// (then the result is limit + 1). Linear, no allocation.
int jsonNestingDepth(const std::string& text, int limit = kMaxJsonDepth);

// Parses one message line. False with a parse_error (which says why: malformed, or nested deeper
// than max_depth) and *out left null; the line's size is bounded by the framer (--max-line-bytes).
bool parseMessage(const std::string& line, json* out, Error* error, int max_depth = kMaxJsonDepth);

// Whether `id` may be echoed: an integer (signed or unsigned 64-bit) or a string of at most
// kMaxIdBytes bytes. Anything else is answered with id null.
bool isEchoableId(const json& id);
// msg["id"] when msg is an object with an echoable id, else null.
json echoableId(const json& msg);

}  // namespace faep::proto
