// Hostile clients that cost the server work rather than crash it (issue #19, stress): floods of junk,
// of requests and of large lines beside a well-behaved client (bounded turns per connection), the
// limit on refused messages in a row (--max-consecutive-errors, written from PROTOCOL.md "Framing"
// alone) and the per-connection session quota (--max-sessions-per-connection). Each asserts the
// typed error, that the server stays up and that a fresh client's hello comes within 100 ms.
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/hostile_helpers.h"
#include "tests/integration/wire_client.h"

namespace {

using faep::testing::json;
using faep::testing::Raw;
using faep::testing::req;
using faep::testing::ServerProcess;
using namespace faep::testing::hostile;

// PROTOCOL.md, "Framing": the server's hello names the limit; that many refused messages in a row
// get their errors, then one final too_many_errors (id null) and the close; an accepted message in
// between starts the count again.
TEST(HostileErrors, RefusedMessagesInARowCloseTheConnection) {
  ServerProcess srv("--max-consecutive-errors 10");
  ASSERT_GT(srv.port(), 0);
  Raw r(srv.port(), 10.0);
  json server_hello;
  ASSERT_TRUE(r.next(&server_hello));
  ASSERT_EQ(server_hello["params"]["limits"]["max_consecutive_errors"], 10) << server_hello.dump();
  ASSERT_TRUE(r.call(req("h", "hello", {{"protocol", "faep/1"}}), "h").contains("result"));
  // Nine refusals (parse_error, invalid_request, seven unknown methods), then an accepted request.
  std::string nine = "not json\n{\"id\": 1}\n";
  for (int i = 0; i < 7; ++i) nine += req(10 + i, "no.such.method", json::object()) + "\n";
  for (int round = 0; round < 2; ++round) {
    ASSERT_TRUE(r.send(nine));
    const json l = r.call(req("ok", "session.list", json::object()), "ok");
    ASSERT_TRUE(l.contains("result")) << "closed before the limit: " << l.dump();
  }
  // Ten in a row: ten errors, then the final line and the close.
  ASSERT_TRUE(r.send(nine + req(99, "no.such.method", json::object()) + "\n"));
  json m;
  int errors = 0;
  json final_line;
  while (r.next(&m)) {
    ASSERT_TRUE(m.contains("error")) << m.dump();
    if (m["error"]["class"] == "too_many_errors") {
      final_line = m;
      break;
    }
    ++errors;
  }
  EXPECT_EQ(errors, 10);
  ASSERT_TRUE(final_line.is_object()) << "no too_many_errors line";
  expectError(final_line, "too_many_errors");
  EXPECT_TRUE(final_line["id"].is_null());
  EXPECT_EQ(final_line["error"]["code"], -32014);
  EXPECT_EQ(final_line["error"]["data"]["max_consecutive_errors"], 10);
  EXPECT_EQ(final_line["error"]["data"]["last_class"], "method_not_found");
  EXPECT_FALSE(r.next(&m)) << "the connection stayed open after too_many_errors: " << m.dump();
  expectServing(srv);
  EXPECT_EQ(srv.stop(), 0);
}

// One connection holds at most --max-sessions-per-connection sessions, counting those being built:
// a pipelined storm of creates gets that many sessions and session_limit for the rest; another
// connection still gets its own.
TEST(HostileSessions, OneConnectionCannotHoldEverySessionSlot) {
  ServerProcess srv("--max-sessions 8 --max-sessions-per-connection 2 --max-request-rate 0");
  ASSERT_GT(srv.port(), 0);
  Raw storm(srv.port());
  ASSERT_TRUE(storm.hello().contains("result"));
  std::string burst;
  for (int i = 0; i < 6; ++i) burst += req(i, "session.create", createParams()) + "\n";
  ASSERT_TRUE(storm.send(burst));
  int created = 0, refused = 0;
  json m;
  for (int n = 0; n < 50 && created + refused < 6 && storm.next(&m); ++n) {
    if (!m.contains("id") || !m["id"].is_number_integer()) continue;
    if (m.contains("result")) {
      ++created;
    } else {
      expectError(m, "session_limit");
      EXPECT_EQ(m["error"]["data"]["max_sessions_per_connection"], 2) << m.dump();
      ++refused;
    }
  }
  EXPECT_EQ(created, 2);
  EXPECT_EQ(refused, 4);
  Raw other(srv.port());
  ASSERT_TRUE(other.hello().contains("result"));
  const json c = create(other);
  EXPECT_TRUE(c.contains("result")) << c.dump().substr(0, 400);
  expectServing(srv);
  EXPECT_EQ(srv.stop(), 0);
}

// Floods beside a well-behaved client: junk lines, valid requests and lines of 512 KiB, each from
// clients that read their replies (so that only the work, not the outgoing budget, is at stake) and
// are never closed (--max-consecutive-errors 0, no rate limit). The server reads each connection in
// bounded turns: fresh clients and the well-behaved one are answered throughout.
TEST(HostileFairness, FloodingClientsDoNotStarveTheOthers) {
  ServerProcess srv("--max-request-rate 0 --max-consecutive-errors 0 --max-connections 32");
  ASSERT_GT(srv.port(), 0);
  Raw good(srv.port());
  ASSERT_TRUE(good.hello().contains("result"));
  std::atomic<bool> stop{false};
  std::string junk;
  for (int i = 0; i < 32768; ++i) junk += "x\n";  // 64 KiB: 32768 parse errors
  std::string requests;
  for (int i = 0; i < 1500; ++i) requests += req(i, "session.list", json::object()) + "\n";
  const std::string big = req(1, "session.list", {{"pad", std::string(512 * 1024, 'p')}}) + "\n";  // invalid_params
  const std::vector<const std::string*> kinds = {&junk, &junk, &requests, &requests, &big, &big};
  std::vector<std::thread> threads;
  std::vector<std::unique_ptr<Raw>> floods;
  std::vector<std::atomic<long>> replies(kinds.size());  // reply bytes per flood
  for (size_t k = 0; k < kinds.size(); ++k) {
    floods.push_back(std::make_unique<Raw>(srv.port(), 10.0));
    ASSERT_TRUE(floods[k]->ok());
  }
  for (size_t k = 0; k < kinds.size(); ++k) {
    threads.emplace_back([&, k] {
      Raw& f = *floods[k];
      std::thread reader([&] {  // bytes only: parsing millions of replies here would load the host
        char b[65536];
        for (ssize_t n; !stop && (n = recv(f.fd(), b, sizeof b, 0)) > 0;) replies[k] += n;
      });
      // Bounded in count and time: at most 4000 chunks, until the checks below are done.
      for (int i = 0; i < 4000 && !stop && f.send(*kinds[k]); ++i) {
      }
      stop = true;
      reader.join();
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the floods are under way
  for (int i = 0; i < 5; ++i) {
    expectServing(srv);
    const json l = good.call(req(100 + i, "session.list", json::object()), 100 + i);
    EXPECT_TRUE(l.contains("result")) << "the well-behaved client got no answer: " << l.dump();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const bool still_flooding = !stop;
  stop = true;
  for (auto& f : floods) ::shutdown(f->fd(), SHUT_RDWR);  // wakes blocked sends and receives
  for (auto& t : threads) t.join();
  EXPECT_TRUE(still_flooding) << "a flood ended before the checks did: the test did not test fairness";
  for (size_t k = 0; k < kinds.size(); ++k) EXPECT_GT(replies[k].load(), 0) << "flood " << k << " was never served";
  expectServing(srv);
  EXPECT_EQ(srv.stop(), 0);
}

}  // namespace
