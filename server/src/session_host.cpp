// The session's threads (session_host.h): the worker's task queue, the live planner thread's
// rounds and tasks, shutdown and teardown. Not here: what the tasks do, sockets, JSON.
#include "session_host.h"

#include <malloc.h>

#include <algorithm>
#include <cstdio>
#include <utility>

#include "faep/proto/ranges.h"
#include "snapshot_store.h"

namespace faep::server {

void Session::startWorker() {
  worker_ = std::thread([this] { loop(); });
}

void Session::startPlanner() {
  planner_ = std::thread([this] { plannerLoop(); });
}

void Session::requestRound(std::function<void()> round) {
  round = observed(std::move(round));
  {
    std::lock_guard<std::mutex> lock(pmu_);
    if (pstop_) return;
    round_ = std::move(round);
  }
  pcv_.notify_one();
}

void Session::postPlanner(std::function<void()> task) {
  task = observed(std::move(task));
  {
    std::lock_guard<std::mutex> lock(pmu_);
    if (pstop_) return;
    ptasks_.push_back(std::move(task));
  }
  pcv_.notify_one();
}

namespace {
thread_local size_t t_charge = 0;

int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Holds a task's bytes in Session::queued_bytes_ until the task has run or was dropped. It shares
// the counter: the task may hold the last reference to its session (one ended by the planning
// budget), and the session is then gone before the charge is released.
struct Charge {
  std::shared_ptr<std::atomic<size_t>> counter;
  size_t bytes;
  Charge(std::shared_ptr<std::atomic<size_t>> c, size_t n) : counter(std::move(c)), bytes(n) { *counter += n; }
  ~Charge() { *counter -= bytes; }
};
}  // namespace

void Session::chargeNextPost(size_t bytes) { t_charge = bytes; }

void Session::acceptStamp(double stamp, const std::string& field) {
  proto::checkStampOrder(stamp, last_accepted_stamp_.load(), field);
  last_accepted_stamp_ = stamp;
}

double Session::takeLongestCallS() {
  const int64_t now = nowNs();
  int64_t longest = longest_done_ns_.exchange(0);
  for (const auto* since : {&worker_busy_since_, &planner_busy_since_}) {
    const int64_t t = since->load();
    if (t > 0) longest = std::max(longest, now - t);
  }
  return static_cast<double>(longest) * 1e-9;
}

bool Session::runTimed(const std::function<void()>& job, std::atomic<int64_t>* busy_since, std::string* what) {
  const int64_t start = nowNs();
  busy_since->store(start);
  bool ok = true;
  try {
    job();
  } catch (const std::exception& e) {
    *what = *e.what() ? e.what() : "exception without a message";
    ok = false;
  } catch (...) {
    *what = "unknown exception";
    ok = false;
  }
  // Kept before the call counts as idle, so that a look in between sees it either way.
  const int64_t took = nowNs() - start;
  int64_t seen = longest_done_ns_.load();
  while (took > seen && !longest_done_ns_.compare_exchange_weak(seen, took)) {
  }
  busy_since->store(0);
  return ok;
}

void Session::post(std::function<void()> task) {
  if (!ingest) task = observed(std::move(task));  // lockstep: the worker owns `planning`
  if (const size_t n = std::exchange(t_charge, 0); n > 0) {
    auto charge = std::make_shared<Charge>(queued_bytes_, n);
    task = [charge, task = std::move(task)] { task(); };
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stop_) return;
    tasks_.push_back(std::move(task));
  }
  cv_.notify_one();
}

size_t Session::queueDepth() {
  std::lock_guard<std::mutex> lock(mu_);
  return tasks_.size();
}

void Session::shutdown(bool final_snapshot) {
  std::deque<std::function<void()>> dropped;
  std::function<void()> dropped_round;
  {
    std::lock_guard<std::mutex> lock(pmu_);
    pstop_ = true;
    dropped.swap(ptasks_);
    dropped_round.swap(round_);
  }
  pcv_.notify_one();
  if (planner_.joinable() && planner_.get_id() != std::this_thread::get_id()) planner_.join();
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!stop_) final_snapshot_ = final_snapshot;
    stop_ = true;
    tasks_.clear();
  }
  cv_.notify_one();
  if (worker_.joinable() && worker_.get_id() != std::this_thread::get_id()) worker_.join();
  if (observer) observer->closed(*this);
}

std::function<void()> Session::observed(std::function<void()> task) {
  if (!observer) return task;
  return [this, task = std::move(task)] {
    task();
    observe();
  };
}

void Session::observe() {
  {
    std::lock_guard<std::mutex> lock(mu_), plock(pmu_);
    if (stop_ || pstop_) return;
  }
  try {
    observer->afterTask(*this);
  } catch (const std::exception& e) {  // the viewer must never end a session
    std::fprintf(stderr, "faep serve: session %s: viewer: %s\n", id.c_str(), e.what());
  }
}

Session::~Session() {
  bool on_own_thread = false;
  if (worker_.joinable() || planner_.joinable()) {
    shutdown();
    for (std::thread* t : {&worker_, &planner_}) {
      if (t->joinable()) {
        t->detach();
        on_own_thread = true;
      }
    }
  }
  if (on_own_thread) return;  // the last reference went on a session thread: leave the rest to it
  ingest.reset();
  planning.reset();
  recorder.reset();
  // A session's map and planner are large, short-lived allocations spread over per-thread malloc
  // arenas; hand the freed pages back so that a long-running server's RSS tracks its live
  // sessions (scripts/soak) instead of its fragmentation high-water mark.
  malloc_trim(0);
}

void Session::loop() {
  const auto wait = std::chrono::duration<double>(std::max(0.01, snapshot_interval_s));
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (snapshot_path.empty()) cv_.wait(lock, [&] { return stop_ || !tasks_.empty(); });
      else cv_.wait_for(lock, wait, [&] { return stop_ || !tasks_.empty(); });
      if (stop_) {
        const bool keep = final_snapshot_;
        lock.unlock();
        if (keep) snapshotNow(*this);
        else if (!snapshot_path.empty() && !keep_files) std::remove(snapshot_path.c_str());
        return;
      }
      if (!tasks_.empty()) {
        task = std::move(tasks_.front());
        tasks_.pop_front();
      }
    }
    if (task) {
      // On failure `task` (which holds the session) is the last thing this thread lets go of.
      std::string failed;
      if (!runTimed(task, &worker_busy_since_, &failed)) {
        fail("worker", failed);
        if (!snapshot_path.empty()) std::remove(snapshot_path.c_str());
        return;
      }
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (stop_ && abandoned_) return;  // ended by the planning budget: nothing more, no snapshot
      }
    }
    snapshotIfDue(*this);
  }
}

void Session::plannerLoop() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock<std::mutex> lock(pmu_);
      pcv_.wait(lock, [&] { return pstop_ || !ptasks_.empty() || round_; });
      if (pstop_) return;
      if (!ptasks_.empty()) {
        job = std::move(ptasks_.front());
        ptasks_.pop_front();
      } else {
        job.swap(round_);
      }
    }
    // A planner that throws is a bug: it ends this session, never the server.
    std::string failed;
    if (!runTimed(job, &planner_busy_since_, &failed)) {
      fail("planner thread", failed);
      return;
    }
    std::lock_guard<std::mutex> lock(pmu_);
    if (pstop_) return;  // `job` may hold the last reference: let go of it only on the way out
  }
}

void Session::abandon() {
  ended_ = true;
  std::deque<std::function<void()>> dropped, dropped_tasks;
  std::function<void()> dropped_round;
  {
    std::lock_guard<std::mutex> lock(pmu_);
    pstop_ = true;
    dropped.swap(ptasks_);
    dropped_round.swap(round_);
  }
  pcv_.notify_one();
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
    abandoned_ = true;
    final_snapshot_ = false;
    dropped_tasks.swap(tasks_);
  }
  cv_.notify_one();
  if (!snapshot_path.empty()) std::remove(snapshot_path.c_str());
}

void Session::fail(const char* thread, const std::string& what) {
  std::fprintf(stderr, "faep serve: session %s: %s failed: %s; session ended\n", id.c_str(), thread, what.c_str());
  abandon();
  if (on_failure) on_failure(what);
}

}  // namespace faep::server
