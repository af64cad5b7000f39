// A connection's outgoing queue under a byte budget (PROTOCOL.md, "status" and "overloaded"): past
// the budget the oldest status lines and the trajectories superseded by a newer one of the same
// session are dropped, a status that still does not fit is dropped; past twice the budget the
// client is not reading at all (overloaded). Every operation is O(1) amortised: each line is
// indexed once and dropped at most once, never found by walking the queue.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <list>
#include <map>
#include <string>

namespace faep::server {

class Outbox {
 public:
  struct Line {
    std::string data;
    bool droppable = false;   // status: a newer one follows
    bool trajectory = false;  // superseded by a newer trajectory of the same session
    std::string session;
  };
  enum class Verdict { kQueued, kDropped, kOverloaded };

  explicit Outbox(size_t budget_bytes) : budget_(budget_bytes) {}
  // Queues the line, making room as above. kOverloaded: nothing was queued; the caller sends its
  // final `overloaded` (see clearForFinal) and closes.
  Verdict push(Line line);
  // The front line stays put while it is on the wire (never dropped); popFront when written.
  bool empty() const { return lines_.empty(); }
  const std::string& front() const { return lines_.front().data; }
  void popFront();
  // Drops everything but the front line (it may be half written) and queues `final_line`.
  void clearForFinal(std::string final_line);
  size_t bytes() const { return bytes_; }
  size_t size() const { return lines_.size(); }
  uint64_t dropped() const { return dropped_; }

 private:
  using Iter = std::list<Line>::iterator;
  void erase(Iter it);
  // Drops the oldest entries of `index` (not the front line) while over the budget for `incoming`
  // more bytes; all of them when all_of_them.
  void dropFrom(std::deque<Iter>* index, size_t incoming, bool all_of_them);

  size_t budget_;
  size_t bytes_ = 0;
  uint64_t dropped_ = 0;
  std::list<Line> lines_;
  std::deque<Iter> status_;                           // droppable lines, oldest first
  std::map<std::string, std::deque<Iter>> trajectories_;  // per session, oldest first
};

}  // namespace faep::server
