// Depth-bounded parsing of untrusted lines and echoable request ids (safe_json.h).
#include "faep/proto/safe_json.h"

namespace faep::proto {

int jsonNestingDepth(const std::string& text, int limit) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > deepest) deepest = depth;
      if (deepest > limit) return limit + 1;
    } else if (c == ']' || c == '}') {
      --depth;  // unbalanced text is the parser's to reject
    }
  }
  return deepest;
}

bool parseMessage(const std::string& line, json* out, Error* error, int max_depth) {
  *out = json();
  const int depth = jsonNestingDepth(line, max_depth);
  if (depth > max_depth) {
    *error = makeError(ErrorClass::kParseError,
                       "JSON nested deeper than " + std::to_string(max_depth) + " levels (" +
                           std::to_string(line.size()) + " bytes); message skipped",
                       {{"max_depth", max_depth}});
    return false;
  }
  json msg = json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (msg.is_discarded()) {
    *error = makeError(ErrorClass::kParseError, "malformed JSON line (" + std::to_string(line.size()) + " bytes)");
    return false;
  }
  *out = std::move(msg);
  return true;
}

bool isEchoableId(const json& id) {
  if (id.is_number_integer()) return true;  // signed and unsigned
  return id.is_string() && id.get_ref<const std::string&>().size() <= kMaxIdBytes;
}

json echoableId(const json& msg) {
  if (!msg.is_object()) return json();
  const auto it = msg.find("id");
  if (it == msg.end() || !isEchoableId(*it)) return json();
  return *it;
}

}  // namespace faep::proto
