// One session's fan-out to its watching pages: the whole current state (for pages that join late)
// and, per page, what changed since it was last written to. A page whose writes lag gets the
// changes merged into fewer, larger messages; the producer never waits for a page.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_set>
#include <vector>

#include "faep/viewer/viewer_model.h"

namespace faep::viewer {

struct OutMessage {
  bool binary = false;
  std::shared_ptr<const std::string> data;
};

class ViewerHub {
 public:
  ViewerHub(std::string hello_json, size_t voxel_count);

  // Producer (any thread): applies the update to the whole state and to every page's pending set,
  // then wakes the pages that were waiting.
  void push(const ViewerUpdate& update);

  // A page joins: everything is pending for it. notify is called (from push's thread) when the page
  // was idle and something new arrived; the page then calls take().
  int attach(std::function<void()> notify);
  void detach(int page);
  // The messages for the page now: hello and the whole state for a new page, else the merged
  // changes; empty (and the page counts as idle) when nothing is new.
  std::vector<OutMessage> take(int page);
  // The whole state as a new page would get it (the report's inline view).
  std::vector<OutMessage> snapshot() const;

  int pages() const;
  // Bytes handed to pages so far, and the pages that ever joined.
  uint64_t bytesSent() const;
  int pagesServed() const;

 private:
  struct Page {
    std::function<void()> notify;
    bool full = true;   // owes the whole state
    bool idle = false;  // waits for notify
    std::unordered_set<uint32_t> dirty;  // voxels changed since the last write
    uint64_t frontiers_sent = 0, plan_sent = 0, live_sent = 0;
    size_t flown_sent = 0;
  };
  std::vector<OutMessage> build(Page* page) const;

  mutable std::mutex mutex_;
  std::shared_ptr<const std::string> hello_;
  std::vector<bool> occupied_;  // per map voxel, a bit (the city's map: 170 M voxels)
  std::shared_ptr<const std::string> frontiers_, plan_;
  std::string live_;
  uint64_t frontiers_version_ = 0, plan_version_ = 0, live_version_ = 0;
  std::vector<FlownPoint> flown_;
  std::map<int, Page> pages_;
  int next_page_ = 1;
  uint64_t bytes_sent_ = 0;
};

}  // namespace faep::viewer
