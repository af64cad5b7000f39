// The faep/1 framing state machine (framer.h).
#include "faep/server/framer.h"

#include <algorithm>
#include <cstring>

#include "faep/proto/ranges.h"
#include "faep/proto/safe_json.h"

namespace faep::server {

using proto::ErrorClass;

size_t Framer::feed(const char* data, size_t n, std::vector<FramerEvent>* out, size_t max_events) {
  size_t i = 0;
  const size_t first = out->size();
  while (i < n && state_ != State::kDead && out->size() - first < max_events) {
    switch (state_) {
      case State::kLine: {
        const char* nl = static_cast<const char*>(std::memchr(data + i, '\n', n - i));
        const size_t take = nl ? static_cast<size_t>(nl - (data + i)) : n - i;
        if (line_.size() + take > max_line_) {
          FramerEvent e;
          e.kind = FramerEvent::Kind::kError;
          e.error = proto::makeError(ErrorClass::kLineTooLong,
                                     "line longer than the limit of " + std::to_string(max_line_) +
                                         " bytes; skipped to the next newline",
                                     {{"limit_bytes", max_line_}});
          out->push_back(std::move(e));
          line_.clear();
          state_ = State::kSkipLine;
          continue;  // re-scan the same bytes in kSkipLine
        }
        line_.append(data + i, take);
        i += take;
        if (nl) {
          ++i;
          onLine(out);
        }
        break;
      }
      case State::kSkipLine: {
        const char* nl = static_cast<const char*>(std::memchr(data + i, '\n', n - i));
        if (!nl) return n;
        i = static_cast<size_t>(nl - data) + 1;
        state_ = State::kLine;
        break;
      }
      case State::kAttachment: {
        const size_t take = std::min(remaining_, n - i);
        pending_.attachment.append(data + i, take);
        i += take;
        remaining_ -= take;
        if (remaining_ == 0) {
          FramerEvent e;
          e.message = std::move(pending_);
          pending_ = FramedMessage();
          out->push_back(std::move(e));
          state_ = State::kLine;
        }
        break;
      }
      case State::kSkipAttachment: {
        const size_t take = std::min(remaining_, n - i);
        i += take;
        remaining_ -= take;
        if (remaining_ == 0) state_ = State::kLine;
        break;
      }
      case State::kDead: return n;
    }
  }
  return state_ == State::kDead ? n : i;
}

void Framer::onLine(std::vector<FramerEvent>* out) {
  std::string line;
  line.swap(line_);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.find_first_not_of(" \t") == std::string::npos) return;  // blank lines are skipped (and are not activity)
  FramerEvent e;
  e.kind = FramerEvent::Kind::kError;
  proto::json msg;
  // Depth-bounded: a deeply nested line is refused before any value is built (safe_json.h).
  if (!proto::parseMessage(line, &msg, &e.error)) {
    out->push_back(std::move(e));
    return;
  }
  if (!msg.is_object()) {
    e.error = proto::makeError(ErrorClass::kInvalidRequest, std::string("a message must be a JSON object, got ") + msg.type_name());
    out->push_back(std::move(e));
    return;
  }
  // Only an integer or a short string is ever echoed; any other id is refused with id null. A
  // refused message's attachment is still skipped, so that framing survives.
  e.id = proto::echoableId(msg);
  bool refused = msg.contains("id") && !proto::isEchoableId(msg["id"]);
  if (refused) {
    e.error = proto::makeError(ErrorClass::kInvalidRequest,
                               "id must be an integer or a string of at most " + std::to_string(proto::kMaxIdBytes) +
                                   " bytes, got " + msg["id"].type_name(),
                               {{"field", "id"}});
  } else {
    // The documented ranges that need no session (PROTOCOL.md, "Ranges"), before dispatch.
    try {
      proto::checkRequestRanges(msg);
    } catch (const proto::ProtocolError& pe) {
      e.error = pe.error;
      refused = true;
    }
  }
  if (msg.contains("attachment_bytes")) {
    const auto& a = msg["attachment_bytes"];
    if (!a.is_number_unsigned() && !(a.is_number_integer() && a.get<int64_t>() >= 0)) {
      // The byte count that follows is unknown: framing cannot be recovered.
      e.kind = FramerEvent::Kind::kFatal;
      e.error = proto::makeError(ErrorClass::kFramingError,
                                 "attachment_bytes must be a non-negative integer; framing lost, closing",
                                 {{"field", "attachment_bytes"}});
      state_ = State::kDead;
      out->push_back(std::move(e));
      return;
    }
    const size_t bytes = a.get<size_t>();
    if (refused) {
      out->push_back(std::move(e));
      remaining_ = bytes;
      state_ = bytes > 0 ? State::kSkipAttachment : State::kLine;
      return;
    }
    if (bytes > max_attachment_) {
      e.error = proto::makeError(ErrorClass::kAttachmentTooLarge,
                                 "attachment_bytes = " + std::to_string(bytes) + " exceeds the limit of " +
                                     std::to_string(max_attachment_) + " bytes; message and attachment skipped",
                                 {{"field", "attachment_bytes"}, {"limit_bytes", max_attachment_}});
      out->push_back(std::move(e));
      remaining_ = bytes;
      state_ = State::kSkipAttachment;
      return;
    }
    if (bytes > 0) {
      pending_.msg = std::move(msg);
      pending_.line_bytes = line.size();
      pending_.attachment.clear();
      pending_.attachment.reserve(bytes);
      remaining_ = bytes;
      state_ = State::kAttachment;
      return;
    }
  }
  if (refused) {
    out->push_back(std::move(e));
    return;
  }
  FramerEvent m;
  m.message.msg = std::move(msg);
  m.message.line_bytes = line.size();
  out->push_back(std::move(m));
}

}  // namespace faep::server
