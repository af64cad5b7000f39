// A session whose worker or planner thread throws (issue #19, kind 3): the session stops, its
// on_failure hook hears what happened once, and later work for it is dropped; the process lives.
// And what the planning budget looks at: the longest call since the last look.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "../../server/src/session_host.h"

namespace {

using faep::server::Session;

struct FailureLog {
  std::mutex mu;
  std::condition_variable cv;
  std::string what;
  int calls = 0;
  void hook(Session* s) {
    s->on_failure = [this](const std::string& w) {
      std::lock_guard<std::mutex> lock(mu);
      what = w;
      ++calls;
      cv.notify_all();
    };
  }
  bool waitForOne() {
    std::unique_lock<std::mutex> lock(mu);
    return cv.wait_for(lock, std::chrono::seconds(10), [&] { return calls > 0; });
  }
};

TEST(ServerSessionFailure, AWorkerThatThrowsEndsItsSessionAndDropsWhatWasQueued) {
  FailureLog log;
  auto s = std::make_shared<Session>();
  s->id = "t1";
  log.hook(s.get());
  s->startWorker();
  std::atomic<int> ran{0};
  s->post([&] { ran += 1; });
  s->post([] { throw std::runtime_error("boom"); });
  s->post([&] { ran += 100; });  // queued behind the failure: never runs
  ASSERT_TRUE(log.waitForOne());
  s->post([&] { ran += 1000; });  // the session has stopped
  s->shutdown();
  EXPECT_EQ(log.what, "boom");
  EXPECT_EQ(log.calls, 1);
  EXPECT_EQ(ran.load(), 1);
}

TEST(ServerSessionFailure, APlannerThreadThatThrowsStopsTheWorkerToo) {
  FailureLog log;
  auto s = std::make_shared<Session>();
  s->id = "t2";
  log.hook(s.get());
  s->startWorker();
  s->startPlanner();
  s->postPlanner([] { throw std::length_error("planner blew up"); });
  ASSERT_TRUE(log.waitForOne());
  std::atomic<int> ran{0};
  s->post([&] { ++ran; });
  s->postPlanner([&] { ++ran; });
  s->requestRound([&] { ++ran; });
  s->shutdown();
  EXPECT_EQ(log.what, "planner blew up");
  EXPECT_EQ(log.calls, 1);
  EXPECT_EQ(ran.load(), 0);
}

// A call that finished between two looks of the planning budget is seen by the next look (it is not
// only the call running at the moment of the look), once.
TEST(ServerSessionBudget, AFinishedCallIsSeenByTheNextLookOnce) {
  auto s = std::make_shared<Session>();
  s->id = "t3";
  s->startWorker();
  std::mutex mu;
  std::condition_variable cv;
  bool second_ran = false;
  s->post([] { std::this_thread::sleep_for(std::chrono::milliseconds(20)); });  // at least 20 ms
  s->post([&] {
    std::lock_guard<std::mutex> lock(mu);
    second_ran = true;
    cv.notify_all();
  });
  {
    std::unique_lock<std::mutex> lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(10), [&] { return second_ran; }));
  }
  EXPECT_GE(s->takeLongestCallS(), 0.02);  // the first call has finished: only its record remains
  s->shutdown();
  s->takeLongestCallS();                   // whatever the second call took
  EXPECT_EQ(s->takeLongestCallS(), 0.0);  // nothing ran since the last look
}

// A charged task (a frame's bytes count against the connection's incoming budget) that holds the
// last reference to its session, ended by the planning budget while the task runs: the session goes
// with the task. The charge is released after that and must not touch the freed session (it did:
// heap-use-after-free under TSan in HostileBudget, caught here by test-asan and test-tsan).
TEST(ServerSessionBudget, AnAbandonedSessionGoesWithItsLastChargedTask) {
  auto s = std::make_shared<Session>();
  s->id = "t4";
  s->startWorker();
  std::weak_ptr<Session> weak = s;
  auto gate = std::make_shared<std::pair<std::mutex, std::condition_variable>>();
  auto state = std::make_shared<int>(0);  // 1: the task runs; 2: it may return
  Session::chargeNextPost(4096);
  s->post([keep = s, gate, state] {
    std::unique_lock<std::mutex> lock(gate->first);
    *state = 1;
    gate->second.notify_all();
    gate->second.wait_for(lock, std::chrono::seconds(10), [&] { return *state == 2; });
  });
  {
    std::unique_lock<std::mutex> lock(gate->first);
    ASSERT_TRUE(gate->second.wait_for(lock, std::chrono::seconds(10), [&] { return *state == 1; }));
  }
  EXPECT_EQ(s->queuedBytes(), 4096u);
  s->abandon();
  s.reset();  // the running task now holds the last reference
  {
    std::lock_guard<std::mutex> lock(gate->first);
    *state = 2;
  }
  gate->second.notify_all();
  for (int i = 0; i < 1000 && !weak.expired(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(weak.expired());
  // The worker releases the charge just after the session's destruction: let it get there before
  // the process ends (a sanitizer report ends the process non-zero).
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
}

}  // namespace
