// Whole state and per-page pending changes of one viewed session.
#include "faep/viewer/viewer_hub.h"

#include <cstdio>

#include "faep/viewer/wire.h"

namespace faep::viewer {
namespace {

// "{...}" + the flown points -> "{...,"flown":[[t,x,y,z],...]}".
std::string withFlown(const std::string& live, const std::vector<FlownPoint>& flown, size_t from) {
  std::string out = live.substr(0, live.size() - 1);
  out += ",\"flown\":[";
  char buf[96];
  for (size_t i = from; i < flown.size(); ++i) {
    const FlownPoint& p = flown[i];
    std::snprintf(buf, sizeof buf, "%s[%.2f,%.3f,%.3f,%.3f]", i > from ? "," : "", p.t_s, p.x, p.y, p.z);
    out += buf;
  }
  out += "]}";
  return out;
}

}  // namespace

ViewerHub::ViewerHub(std::string hello_json, size_t voxel_count)
    : hello_(std::make_shared<const std::string>(std::move(hello_json))), occupied_(voxel_count, false) {}

void ViewerHub::push(const ViewerUpdate& u) {
  std::vector<std::function<void()>> wake;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const uint32_t i : u.added)
      if (i < occupied_.size()) occupied_[i] = true;
    for (const uint32_t i : u.removed)
      if (i < occupied_.size()) occupied_[i] = false;
    if (u.frontiers) {
      frontiers_ = u.frontiers;
      ++frontiers_version_;
    }
    if (u.plan) {
      plan_ = u.plan;
      ++plan_version_;
    }
    if (!u.live.empty()) {
      live_ = u.live;
      ++live_version_;
    }
    flown_.insert(flown_.end(), u.flown.begin(), u.flown.end());
    for (auto& [id, page] : pages_) {
      if (!page.full) {
        page.dirty.insert(u.added.begin(), u.added.end());
        page.dirty.insert(u.removed.begin(), u.removed.end());
      }
      if (page.idle) {
        page.idle = false;
        wake.push_back(page.notify);
      }
    }
  }
  for (const auto& w : wake) w();
}

int ViewerHub::attach(std::function<void()> notify) {
  std::lock_guard<std::mutex> lock(mutex_);
  const int id = next_page_++;
  pages_[id].notify = std::move(notify);
  return id;
}

void ViewerHub::detach(int page) {
  std::lock_guard<std::mutex> lock(mutex_);
  pages_.erase(page);
}

std::vector<OutMessage> ViewerHub::build(Page* page) const {
  std::vector<OutMessage> out;
  if (page->full) {
    out.push_back({false, hello_});
    std::vector<uint32_t> all;
    for (size_t i = 0; i < occupied_.size(); ++i)
      if (occupied_[i]) all.push_back(static_cast<uint32_t>(i));
    out.push_back({true, std::make_shared<const std::string>(encodeVoxelDelta(all, {}, true))});
    page->full = false;
    page->dirty.clear();
  } else if (!page->dirty.empty()) {
    std::vector<uint32_t> added, removed;
    for (const uint32_t i : page->dirty) (occupied_[i] ? added : removed).push_back(i);
    page->dirty.clear();
    out.push_back({true, std::make_shared<const std::string>(encodeVoxelDelta(added, removed, false))});
  }
  if (frontiers_ && page->frontiers_sent != frontiers_version_) {
    out.push_back({true, frontiers_});
    page->frontiers_sent = frontiers_version_;
  }
  if (plan_ && page->plan_sent != plan_version_) {
    out.push_back({false, plan_});
    page->plan_sent = plan_version_;
  }
  if (!live_.empty() && page->live_sent != live_version_) {
    out.push_back({false, std::make_shared<const std::string>(withFlown(live_, flown_, page->flown_sent))});
    page->live_sent = live_version_;
    page->flown_sent = flown_.size();
  }
  return out;
}

std::vector<OutMessage> ViewerHub::take(int id) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = pages_.find(id);
  if (it == pages_.end()) return {};
  std::vector<OutMessage> out = build(&it->second);
  it->second.idle = out.empty();
  for (const OutMessage& m : out) bytes_sent_ += m.data->size();
  return out;
}

std::vector<OutMessage> ViewerHub::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Page fresh;
  return build(&fresh);
}

int ViewerHub::pages() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(pages_.size());
}

uint64_t ViewerHub::bytesSent() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_sent_;
}

int ViewerHub::pagesServed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return next_page_ - 1;
}

}  // namespace faep::viewer
