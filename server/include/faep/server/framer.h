// faep/1 framing: one JSON object per line, optionally followed by `attachment_bytes` raw bytes.
// An incremental parser that turns a byte stream into messages and typed errors: framing, JSON
// (depth-bounded), ids, and the number ranges that need no session (proto/ranges.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "faep/proto/messages.h"

namespace faep::server {

struct FramedMessage {
  proto::json msg;
  std::string attachment;
  size_t line_bytes = 0;  // the JSON line's length (the incoming budget counts it)
};

struct FramerEvent {
  enum class Kind {
    kMessage,  // msg (+ attachment)
    kError,    // the message was skipped, framing intact; answer with error (id when known)
    kFatal,    // framing lost: send error as the final line and close
  };
  Kind kind = Kind::kMessage;
  FramedMessage message;
  proto::Error error;
  proto::json id;  // request id of the failed message when it was readable, else null
};

class Framer {
 public:
  Framer(size_t max_line_bytes, size_t max_attachment_bytes)
      : max_line_(max_line_bytes), max_attachment_(max_attachment_bytes) {}
  // Consumes bytes until n are consumed or max_events events were appended to out; returns the
  // bytes consumed (the caller feeds the rest later: the server bounds its work per turn).
  size_t feed(const char* data, size_t n, std::vector<FramerEvent>* out, size_t max_events = SIZE_MAX);
  // True while an attachment is partly received (a disconnect now loses a message).
  bool midMessage() const { return state_ == State::kAttachment || state_ == State::kSkipAttachment || !line_.empty(); }
  bool dead() const { return state_ == State::kDead; }

 private:
  enum class State { kLine, kSkipLine, kAttachment, kSkipAttachment, kDead };
  void onLine(std::vector<FramerEvent>* out);

  size_t max_line_, max_attachment_;
  State state_ = State::kLine;
  std::string line_;
  FramedMessage pending_;
  size_t remaining_ = 0;
};

}  // namespace faep::server
