// The byte-budgeted outgoing queue (outbox.h).
#include "faep/server/outbox.h"

#include <utility>

namespace faep::server {

void Outbox::erase(Iter it) {
  bytes_ -= it->data.size();
  lines_.erase(it);
  ++dropped_;
}

void Outbox::dropFrom(std::deque<Iter>* index, size_t incoming, bool all_of_them) {
  // The front line may be on the wire: if it heads this index, keep it there and start behind it.
  size_t skip = !index->empty() && index->front() == lines_.begin() ? 1 : 0;
  while (index->size() > skip && (all_of_them || bytes_ + incoming > budget_)) {
    const auto pos = index->begin() + static_cast<std::ptrdiff_t>(skip);
    erase(*pos);
    index->erase(pos);
  }
}

Outbox::Verdict Outbox::push(Line line) {
  const size_t n = line.data.size();
  if (bytes_ + n > budget_) {
    if (line.trajectory) {
      auto it = trajectories_.find(line.session);
      if (it != trajectories_.end()) dropFrom(&it->second, n, /*all_of_them=*/true);
    }
    dropFrom(&status_, n, false);
  }
  if (bytes_ + n > budget_ && line.droppable) {
    ++dropped_;
    return Verdict::kDropped;
  }
  if (bytes_ + n > 2 * budget_) return Verdict::kOverloaded;
  bytes_ += n;
  const bool droppable = line.droppable, trajectory = line.trajectory;
  const std::string session = trajectory ? line.session : std::string();
  lines_.push_back(std::move(line));
  const Iter it = std::prev(lines_.end());
  if (droppable) status_.push_back(it);
  if (trajectory) trajectories_[session].push_back(it);
  return Verdict::kQueued;
}

void Outbox::popFront() {
  const Iter it = lines_.begin();
  if (it->droppable && !status_.empty() && status_.front() == it) status_.pop_front();
  if (it->trajectory) {
    auto t = trajectories_.find(it->session);
    if (t != trajectories_.end()) {
      if (!t->second.empty() && t->second.front() == it) t->second.pop_front();
      if (t->second.empty()) trajectories_.erase(t);
    }
  }
  bytes_ -= it->data.size();
  lines_.erase(it);
}

void Outbox::clearForFinal(std::string final_line) {
  while (lines_.size() > 1) erase(std::prev(lines_.end()));
  status_.clear();
  trajectories_.clear();
  if (!lines_.empty()) {
    // The front line stays (half written, perhaps) but is no longer indexed for dropping.
    lines_.front().droppable = lines_.front().trajectory = false;
  }
  Line l;
  l.data = std::move(final_line);
  bytes_ += l.data.size();
  lines_.push_back(std::move(l));
}

}  // namespace faep::server
