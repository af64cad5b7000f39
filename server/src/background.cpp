// The pool of threads for work kept off the I/O threads (background.h).
#include "faep/server/background.h"

#include <cstdio>
#include <exception>

namespace faep::server {

BackgroundJobs::BackgroundJobs(const std::string& name, int threads) : name_(name) {
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { loop(); });
}

BackgroundJobs::~BackgroundJobs() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_) t.join();
}

void BackgroundJobs::post(std::function<void()> job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    jobs_.push_back(std::move(job));
  }
  cv_.notify_one();
}

size_t BackgroundJobs::pending() const {
  std::lock_guard<std::mutex> lock(mu_);
  return jobs_.size() + running_;
}

void BackgroundJobs::loop() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping, and everything queued has run
      job = std::move(jobs_.front());
      jobs_.pop_front();
      ++running_;
    }
    try {
      job();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "faep serve: %s job failed: %s\n", name_.c_str(), e.what());
    } catch (...) {
      std::fprintf(stderr, "faep serve: %s job failed\n", name_.c_str());
    }
    job = nullptr;  // destroy what it held (a session, perhaps) before counting it done
    std::lock_guard<std::mutex> lock(mu_);
    --running_;
  }
}

}  // namespace faep::server
