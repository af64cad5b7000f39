// The server's building blocks against hostile clients (issue #19): the outgoing queue under a
// byte budget (drop policy, overloaded past twice the budget, linear time for a client that never
// reads), unguessable ids, and the background jobs that keep joins off the I/O threads.
#include "faep/server/outbox.h"

#include <gtest/gtest.h>

#include <atomic>
#include <set>

#include "faep/server/background.h"
#include "faep/server/secrets.h"

namespace faep::server {
namespace {

Outbox::Line line(size_t n, bool droppable = false, bool trajectory = false, const std::string& session = "") {
  Outbox::Line l;
  l.data.assign(n, 'x');
  l.droppable = droppable;
  l.trajectory = trajectory;
  l.session = session;
  return l;
}

TEST(Outbox, StatusLinesAreDroppedFirstButNeverTheFrontLine) {
  Outbox box(100);
  EXPECT_EQ(box.push(line(40, true)), Outbox::Verdict::kQueued);  // front: on the wire
  EXPECT_EQ(box.push(line(40, true)), Outbox::Verdict::kQueued);
  EXPECT_EQ(box.push(line(40)), Outbox::Verdict::kQueued);  // a reply: the second status goes
  EXPECT_EQ(box.size(), 2u);
  EXPECT_EQ(box.bytes(), 80u);
  EXPECT_EQ(box.dropped(), 1u);
  // A status that does not fit is dropped itself.
  EXPECT_EQ(box.push(line(40, true)), Outbox::Verdict::kDropped);
  EXPECT_EQ(box.dropped(), 2u);
  box.popFront();
  EXPECT_EQ(box.bytes(), 40u);
}

TEST(Outbox, SupersededTrajectoriesGoButTheNewestStays) {
  Outbox box(100);
  box.push(line(10));  // front
  box.push(line(40, false, true, "a"));
  box.push(line(40, false, true, "b"));
  // A newer trajectory of a: the older one of a is dropped, b's is kept.
  EXPECT_EQ(box.push(line(40, false, true, "a")), Outbox::Verdict::kQueued);
  EXPECT_EQ(box.size(), 3u);
  EXPECT_EQ(box.bytes(), 90u);
  EXPECT_EQ(box.dropped(), 1u);
}

TEST(Outbox, PastTwiceTheBudgetTheClientIsOverloaded) {
  Outbox box(100);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(box.push(line(40)), Outbox::Verdict::kQueued);  // replies: never dropped
  EXPECT_EQ(box.push(line(40)), Outbox::Verdict::kOverloaded);
  box.clearForFinal("overloaded\n");
  EXPECT_EQ(box.size(), 2u);  // the front (maybe half written) and the final line
  EXPECT_EQ(box.bytes(), 40u + 11u);
}

TEST(Outbox, AClientThatNeverReadsCostsLinearTime) {
  // A million status lines into a full queue: each push drops one old line in O(1). The old
  // queue walked every line per push (quadratic: minutes).
  Outbox box(1000);
  box.push(line(500));  // front, never written
  for (int i = 0; i < 1000000; ++i) box.push(line(100, true));
  EXPECT_LE(box.bytes(), 1000u);
  EXPECT_GT(box.dropped(), 999000u);
  EXPECT_EQ(box.size(), 6u);  // the front and five status lines
}

TEST(Secrets, IdsAre128RandomBitsAndDistinct) {
  std::set<std::string> seen;
  for (int i = 0; i < 1000; ++i) {
    const std::string id = randomHex128();
    ASSERT_EQ(id.size(), 32u);
    EXPECT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos);
    seen.insert(id);
  }
  EXPECT_EQ(seen.size(), 1000u);
  EXPECT_TRUE(constantTimeEquals("abc", "abc"));
  EXPECT_FALSE(constantTimeEquals("abc", "abd"));
  EXPECT_FALSE(constantTimeEquals("abc", "abcd"));
  EXPECT_FALSE(constantTimeEquals("", "a"));
}

TEST(BackgroundJobs, RunsEveryJobOffTheCallerAndSurvivesThrows) {
  std::atomic<int> ran{0};
  const auto caller = std::this_thread::get_id();
  std::atomic<bool> off_thread{true};
  {
    BackgroundJobs jobs("test", 2);
    for (int i = 0; i < 100; ++i)
      jobs.post([&, i] {
        if (std::this_thread::get_id() == caller) off_thread = false;
        if (i == 50) throw std::runtime_error("boom");
        ++ran;
      });
  }  // the destructor runs what is queued
  EXPECT_EQ(ran.load(), 99);
  EXPECT_TRUE(off_thread.load());
}

}  // namespace
}  // namespace faep::server
