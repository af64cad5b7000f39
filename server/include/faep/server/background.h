// Work that must not run on an I/O thread (joining a session's threads, allocating a session's
// map): a small pool of threads running posted jobs in order of arrival. Jobs that throw are
// logged and dropped; the destructor runs what is queued, then joins.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace faep::server {

class BackgroundJobs {
 public:
  BackgroundJobs(const std::string& name, int threads);
  ~BackgroundJobs();
  BackgroundJobs(const BackgroundJobs&) = delete;
  BackgroundJobs& operator=(const BackgroundJobs&) = delete;
  void post(std::function<void()> job);
  // Jobs queued or running.
  size_t pending() const;

 private:
  void loop();
  std::string name_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  size_t running_ = 0;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace faep::server
