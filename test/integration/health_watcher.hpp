#pragma once
// Watching the ProcessHealth of every process on the test's DDS domain, and sending operator requests
// (the integration tests of the chain and of hw_bridge). Header-only: only the tests that talk DDS
// link toro_dds.
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include "toro/dds/participant.hpp"
#include "toro/dds/types.hpp"

namespace toro::test {

class HealthWatcher {
 public:
  HealthWatcher(const std::string& participant_name, int domain, const std::string& qos_file = "")
      : participant_(participant_name, domain, qos_file) {
    reader_ = participant_.makeReader<toro::msg::ProcessHealth>(toro::dds::topics::kProcessHealth,
                                                                toro::dds::kHealthProfile);
    operator_ = participant_.makeWriter<toro::msg::OperatorRequest>(toro::dds::topics::kOperatorRequest,
                                                                    toro::dds::kOperatorProfile);
  }
  toro::dds::Participant& participant() { return participant_; }
  /// Takes every health sample that arrived: the latest per process.
  void poll() {
    toro::msg::ProcessHealth h;
    while (reader_->take(h)) latest_[h.process().to_string()] = h;
  }
  /// Polls every 20 ms until pred() holds or `timeout` passes; returns pred() after a last poll.
  template <class Pred>
  bool waitFor(Pred pred, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      poll();
      if (pred()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    poll();
    return pred();
  }
  /// The latest health of process `p`, null before its first.
  const toro::msg::ProcessHealth* get(const std::string& p) const {
    auto it = latest_.find(p);
    return it == latest_.end() ? nullptr : &it->second;
  }
  /// The deadline misses process `p` reports on its reader of `topic` (0 when unknown).
  std::uint32_t readerMisses(const std::string& p, const std::string& topic) const {
    const auto* h = get(p);
    if (!h) return 0;
    for (const auto& t : h->topics()) {
      if (t.is_reader() && t.topic().to_string() == topic) return t.deadline_missed();
    }
    return 0;
  }
  /// Sends an operator request with the next sequence number.
  void request(toro::msg::OperatorCommand c) {
    toro::msg::OperatorRequest r;
    r.sequence_number(++seq_);
    r.command(c);
    operator_->write(r);
  }

 private:
  toro::dds::Participant participant_;
  std::unique_ptr<toro::dds::Reader<toro::msg::ProcessHealth>> reader_;
  std::unique_ptr<toro::dds::Writer<toro::msg::OperatorRequest>> operator_;
  std::map<std::string, toro::msg::ProcessHealth> latest_;
  std::uint64_t seq_ = 0;
};

}  // namespace toro::test
