// Session leases (faep/server/lease.h): one owner at a time, takeover only after release or
// expiry, a lost lease is never renewed, and of several servers racing for an expired lease
// exactly one gets it.
#include "faep/server/lease.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

namespace faep::server {
namespace {

class LeaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("faep_lease_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(LeaseTest, OneOwnerUntilReleased) {
  LeaseStore a(dir_.string(), "server-a", 30.0), b(dir_.string(), "server-b", 30.0);
  LeaseInfo holder;
  std::string why;
  EXPECT_EQ(a.acquire("s1", "sec", &holder, &why), LeaseStore::Acquire::kTaken) << why;
  EXPECT_TRUE(a.valid("s1"));
  EXPECT_EQ(b.acquire("s1", "sec", &holder, &why), LeaseStore::Acquire::kHeld);
  EXPECT_EQ(holder.owner, "server-a");
  EXPECT_EQ(holder.secret, "sec");
  EXPECT_GT(holder.expires_unix_s, LeaseStore::nowUnixS() + 20);
  EXPECT_FALSE(b.renew("s1", &why));  // never b's
  // Acquiring again is a renewal for the owner.
  EXPECT_EQ(a.acquire("s1", "sec", &holder, &why), LeaseStore::Acquire::kTaken);
  a.release("s1");
  EXPECT_FALSE(a.valid("s1"));
  EXPECT_FALSE(std::filesystem::exists(a.path("s1")));
  EXPECT_EQ(b.acquire("s1", "sec", &holder, &why), LeaseStore::Acquire::kTaken) << why;
  // a's release of a lease it no longer holds removes nothing.
  a.release("s1");
  EXPECT_TRUE(std::filesystem::exists(b.path("s1")));
}

TEST_F(LeaseTest, ExpiredLeaseIsTakenOverAndTheOldOwnerCannotRenewIt) {
  LeaseStore a(dir_.string(), "server-a", 0.2), b(dir_.string(), "server-b", 30.0);
  LeaseInfo holder;
  std::string why;
  ASSERT_EQ(a.acquire("s1", "sec", &holder, &why), LeaseStore::Acquire::kTaken);
  EXPECT_TRUE(a.renew("s1", &why)) << why;  // within its lease
  EXPECT_EQ(b.acquire("s1", "sec", &holder, &why), LeaseStore::Acquire::kHeld);
  std::this_thread::sleep_for(std::chrono::milliseconds(350));
  EXPECT_FALSE(a.valid("s1"));
  EXPECT_EQ(b.acquire("s1", "sec", &holder, &why), LeaseStore::Acquire::kTaken) << why;
  EXPECT_FALSE(a.renew("s1", &why));
  LeaseInfo on_disk;
  ASSERT_TRUE(b.read("s1", &on_disk));
  EXPECT_EQ(on_disk.owner, "server-b");
}

TEST_F(LeaseTest, LateRenewalIsRefusedEvenIfTheFileIsStillOurs) {
  LeaseStore a(dir_.string(), "server-a", 0.1);
  std::string why;
  ASSERT_EQ(a.acquire("s1", "sec", nullptr, &why), LeaseStore::Acquire::kTaken);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_FALSE(a.renew("s1", &why));
  EXPECT_NE(why.find("expired"), std::string::npos) << why;
}

TEST_F(LeaseTest, TornLeaseFileCountsAsExpired) {
  LeaseStore b(dir_.string(), "server-b", 30.0);
  std::ofstream(b.path("s7")) << "{\"owner\": \"server-a\", \"expi";
  std::string why;
  EXPECT_EQ(b.acquire("s7", "sec", nullptr, &why), LeaseStore::Acquire::kTaken) << why;
}

TEST_F(LeaseTest, ExactlyOneOfManyRacingServersTakesAnExpiredLease) {
  for (int round = 0; round < 20; ++round) {
    const std::string sid = "r" + std::to_string(round);
    {
      LeaseStore dead(dir_.string(), "dead", 0.01);
      ASSERT_EQ(dead.acquire(sid, "sec", nullptr, nullptr), LeaseStore::Acquire::kTaken);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::vector<std::unique_ptr<LeaseStore>> stores;
    for (int k = 0; k < 6; ++k) stores.push_back(std::make_unique<LeaseStore>(dir_.string(), "srv" + std::to_string(k), 30.0));
    std::atomic<int> taken{0};
    std::vector<std::thread> threads;
    for (auto& s : stores)
      threads.emplace_back([&, st = s.get()] {
        if (st->acquire(sid, "sec", nullptr, nullptr) == LeaseStore::Acquire::kTaken) ++taken;
      });
    for (auto& t : threads) t.join();
    EXPECT_EQ(taken.load(), 1) << "round " << round;
    LeaseInfo on_disk;
    ASSERT_TRUE(stores[0]->read(sid, &on_disk));
    int valid = 0;
    for (auto& s : stores) valid += s->valid(sid) ? 1 : 0;
    EXPECT_EQ(valid, 1);
    for (auto& s : stores) {
      if (s->valid(sid)) {
        EXPECT_EQ(on_disk.owner, s->owner());
      }
    }
  }
}

}  // namespace
}  // namespace faep::server
