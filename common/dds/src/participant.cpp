#include "toro/dds/participant.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastrtps/types/TypesBase.h>

#include "toro/core/shutdown.hpp"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace toro::dds {

void Notifier::notify() noexcept {
  if (!in_place_.load(std::memory_order_acquire)) {
    notifyEvent();
    return;
  }
  pending_.store(true, std::memory_order_seq_cst);
  runPending();
}

void Notifier::notifyEvent() noexcept {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++generation_;
  }
  cv_.notify_all();
}

void Notifier::runPending() noexcept {
  // Set-flag-then-try-lock against unlock-then-check-flag: a notify that loses the try-lock is seen by the
  // holder's check after it unlocks. (glibc's try_lock does not fail spuriously; the loop's timed wake-up
  // is the backstop anyway.)
  while (pending_.load(std::memory_order_seq_cst)) {
    if (!work_mutex_.try_lock()) return;
    while (pending_.exchange(false, std::memory_order_seq_cst)) {
      if (in_place_.load(std::memory_order_acquire)) handler_();
    }
    work_mutex_.unlock();
  }
}

void Notifier::runInPlace(std::function<void()> handler) {
  std::lock_guard<std::mutex> lock(work_mutex_);
  handler_ = std::move(handler);
  in_place_.store(handler_ != nullptr, std::memory_order_release);
  pending_.store(true, std::memory_order_seq_cst);  // whatever came before runs at the next runPending
}

void Notifier::stopInPlace() {
  std::lock_guard<std::mutex> lock(work_mutex_);
  in_place_.store(false, std::memory_order_release);
}

bool Notifier::waitFor(std::chrono::nanoseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  // Short slices so that a shutdown signal is noticed promptly even without a notify.
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (generation_ == seen_ && !shutdownRequested()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    cv_.wait_for(lock, std::min<std::chrono::nanoseconds>(deadline - now, std::chrono::milliseconds(50)));
  }
  const bool got = generation_ != seen_;
  seen_ = generation_;
  return got;
}

namespace {

void raise(EndpointStats& s, std::uint32_t bits) { s.events.fetch_or(bits, std::memory_order_acq_rel); }

class WriterListener final : public fdds::DataWriterListener {
 public:
  explicit WriterListener(EndpointBase& owner) : owner_(owner) {}
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& info) override {
    owner_.stats().matched.store(info.current_count, std::memory_order_relaxed);
    raise(owner_.stats(), info.current_count_change > 0 ? kEventMatched : kEventUnmatched);
  }
  void on_offered_deadline_missed(fdds::DataWriter*, const fdds::OfferedDeadlineMissedStatus& s) override {
    owner_.stats().deadline_missed.fetch_add(std::max<std::uint32_t>(1u, static_cast<std::uint32_t>(s.total_count_change)),
                                             std::memory_order_relaxed);
    raise(owner_.stats(), kEventDeadlineMissed);
  }
  void on_liveliness_lost(fdds::DataWriter*, const fdds::LivelinessLostStatus&) override {
    owner_.stats().liveliness_lost.fetch_add(1, std::memory_order_relaxed);
    raise(owner_.stats(), kEventLivelinessLost);
  }

 private:
  EndpointBase& owner_;
};

class ReaderListener final : public fdds::DataReaderListener {
 public:
  ReaderListener(EndpointBase& owner, Notifier* notifier) : owner_(owner), notifier_(notifier) {}
  void on_data_available(fdds::DataReader*) override {
    if (notifier_ != nullptr) notifier_->notify();
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& info) override {
    owner_.stats().matched.store(info.current_count, std::memory_order_relaxed);
    raise(owner_.stats(), info.current_count_change > 0 ? kEventMatched : kEventUnmatched);
    if (notifier_ != nullptr) notifier_->notifyEvent();
  }
  void on_requested_deadline_missed(fdds::DataReader*, const fdds::RequestedDeadlineMissedStatus& s) override {
    owner_.stats().deadline_missed.fetch_add(std::max<std::uint32_t>(1u, static_cast<std::uint32_t>(s.total_count_change)),
                                             std::memory_order_relaxed);
    raise(owner_.stats(), kEventDeadlineMissed);
    if (notifier_ != nullptr) notifier_->notifyEvent();
  }
  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) override {
    if (s.not_alive_count_change > 0 || s.alive_count_change < 0) {
      owner_.stats().liveliness_lost.fetch_add(1, std::memory_order_relaxed);
      raise(owner_.stats(), kEventLivelinessLost);
    } else if (s.alive_count_change > 0) {
      raise(owner_.stats(), kEventLivelinessGained);
    }
    if (notifier_ != nullptr) notifier_->notifyEvent();
  }

 private:
  EndpointBase& owner_;
  Notifier* notifier_;
};

// Listeners must outlive their endpoint; they are owned here, keyed by the Fast DDS entity.
struct ListenerStore {
  std::mutex mutex;
  std::vector<std::pair<const void*, std::unique_ptr<fdds::DataWriterListener>>> writers;
  std::vector<std::pair<const void*, std::unique_ptr<fdds::DataReaderListener>>> readers;
};
ListenerStore& listeners() {
  static ListenerStore store;
  return store;
}

void loadProfilesOnce(const std::string& path) {
  static std::mutex m;
  static std::vector<std::string> loaded;
  std::lock_guard<std::mutex> lock(m);
  if (std::find(loaded.begin(), loaded.end(), path) != loaded.end()) return;
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error("Fast DDS QoS profiles file '" + path + "' does not exist");
  }
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("Fast DDS could not load QoS profiles file '" + path +
                             "' (malformed XML or unknown element; Fast DDS logged the detail)");
  }
  loaded.push_back(path);
}

// DDS Security through Fast DDS's built-in plugins, configured by participant properties (Fast DDS
// docs, "Security"): every file must exist up front so that a typo names the file instead of ending in
// Fast DDS's generic "could not create participant".
void addSecurityProperties(fdds::DomainParticipantQos& qos, const std::string& dir) {
  for (const char* f : kSecurityFiles) {
    const auto path = std::filesystem::path(dir) / f;
    if (!std::filesystem::is_regular_file(path)) {
      throw std::runtime_error(std::string("DDS Security folder '") + dir + "' (" + kSecurityDirEnv +
                               "): no " + f + " (make it with deploy/security/make_security.sh)");
    }
  }
  const std::string base = "file://" + std::filesystem::absolute(dir).lexically_normal().string() + "/";
  auto& props = qos.properties().properties();
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", base + "identity_ca.pem");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", base + "cert.pem");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", base + "key.pem");
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", base + "permissions_ca.pem");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", base + "governance.p7s");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", base + "permissions.p7s");
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

// kDiscoveryEnv: true for discovery through a server, false for the one-machine set-up.
bool discoveryThroughServer() {
  const char* mode = std::getenv(kDiscoveryEnv);
  if (mode == nullptr || *mode == '\0' || std::string(mode) == "local") return false;
  if (std::string(mode) == "server") return true;
  throw std::runtime_error(std::string(kDiscoveryEnv) + "='" + mode + "': expected local or server");
}

// Makes the participant a client of the Discovery Server(s) in kDiscoveryServerEnv. Fast DDS parses the
// list as it does ROS_DISCOVERY_SERVER: the position gives the server's GUID prefix, as
// fast-discovery-server -i makes it.
void addDiscoveryServers(fdds::DomainParticipantQos& qos) {
  const char* list = std::getenv(kDiscoveryServerEnv);
  auto& config = qos.wire_protocol().builtin.discovery_config;
  config.m_DiscoveryServers.clear();
  if (list == nullptr ||
      !eprosima::fastdds::rtps::load_environment_server_info(list, config.m_DiscoveryServers)) {
    throw std::runtime_error(std::string(kDiscoveryEnv) + "=server needs " + kDiscoveryServerEnv +
                             "=ADDRESS:PORT[;ADDRESS:PORT...] (the Fast DDS Discovery Server), got '" +
                             (list != nullptr ? list : "(unset)") + "'");
  }
  config.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
}

}  // namespace

std::string resolveQosFile(const std::string& qos_file) {
  if (!qos_file.empty()) return qos_file;
  if (const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE"); env != nullptr && *env != '\0') return env;
  return std::string(TORO_SOURCE_DIR) + "/deploy/qos/toro_qos.xml";
}

const char* periodicProfile(RunMode mode) noexcept {
  return mode == RunMode::kLockstep ? "lockstep.periodic" : "realtime.periodic";
}

std::chrono::nanoseconds livenessBound(const std::string& profile) noexcept {
  return profile == periodicProfile(RunMode::kLockstep) ? std::chrono::seconds(1) : std::chrono::nanoseconds(0);
}

void EndpointBase::checkBound() noexcept {
  std::int64_t due = due_ns_.load(std::memory_order_relaxed);
  const std::int64_t now = monotonicNs();
  if (due == 0 || now < due) return;
  const std::int64_t missed = (now - due) / bound_ns_ + 1;  // every whole bound since the last sample
  // A sample noted meanwhile moved `due` on: then nothing was missed.
  if (!due_ns_.compare_exchange_strong(due, due + missed * bound_ns_, std::memory_order_relaxed)) return;
  stats_.deadline_missed.fetch_add(static_cast<std::uint32_t>(missed), std::memory_order_relaxed);
  stats_.events.fetch_or(kEventDeadlineMissed, std::memory_order_acq_rel);
}

Participant::Participant(const std::string& name, int domain, const std::string& qos_file,
                         fdds::DomainParticipantListener* listener,
                         const std::optional<std::string>& security_dir)
    : name_(name), domain_(domain) {
  if (security_dir) {
    security_dir_ = *security_dir;
  } else if (const char* env = std::getenv(kSecurityDirEnv); env != nullptr) {
    security_dir_ = env;
  }
  const std::string path = resolveQosFile(qos_file);
  loadProfilesOnce(path);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  const bool through_server = discoveryThroughServer();
  const std::string profile = through_server ? "toro_participant_net" : "toro_participant";
  if (factory->get_participant_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("QoS file '" + path + "' has no participant profile '" + profile + "'");
  }
  if (through_server) addDiscoveryServers(qos);
  qos.name(name);
  if (!security_dir_.empty()) addSecurityProperties(qos, security_dir_);
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos, listener);
  if (participant_ == nullptr) {
    throw std::runtime_error(
        "could not create DDS participant '" + name + "' on domain " + std::to_string(domain) +
        (security_dir_.empty() ? std::string()
                               : " with the DDS Security credentials in '" + security_dir_ +
                                     "' (refused: expired or untrusted certificate, bad signature or a "
                                     "permissions document without a grant for this domain; Fast DDS "
                                     "logged the reason)"));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    throw std::runtime_error("could not create DDS publisher/subscriber for '" + name + "'");
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

void Participant::forget(EndpointBase* e) noexcept {
  endpoints_.erase(std::remove(endpoints_.begin(), endpoints_.end(), e), endpoints_.end());
}

fdds::Topic* Participant::topic(const std::string& name, fdds::TypeSupport& type) {
  for (auto* t : topics_) {
    if (t->get_name() == name) {
      if (t->get_type_name() != type.get_type_name()) {
        throw std::runtime_error("topic '" + name + "' already exists with type " + t->get_type_name());
      }
      return t;
    }
  }
  if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("could not register type " + type.get_type_name());
  }
  fdds::Topic* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw std::runtime_error("could not create topic '" + name + "'");
  topics_.push_back(t);
  return t;
}

namespace detail {

fdds::DataWriter* createWriter(Participant& p, const std::string& topic, fdds::TypeSupport type,
                               const std::string& profile, EndpointBase& owner) {
  fdds::Topic* t = p.topic(topic, type);
  auto listener = std::make_unique<WriterListener>(owner);
  fdds::DataWriter* w = p.publisher()->create_datawriter_with_profile(t, profile, listener.get());
  if (w == nullptr) {
    throw std::runtime_error("could not create writer on '" + topic + "' with QoS profile '" + profile +
                             "' (is the profile in the QoS file?)");
  }
  std::lock_guard<std::mutex> lock(listeners().mutex);
  listeners().writers.emplace_back(w, std::move(listener));
  return w;
}

fdds::DataReader* createReader(Participant& p, const std::string& topic, fdds::TypeSupport type,
                               const std::string& profile, EndpointBase& owner, Notifier* notifier) {
  fdds::Topic* t = p.topic(topic, type);
  auto listener = std::make_unique<ReaderListener>(owner, notifier);
  fdds::DataReader* r = p.subscriber()->create_datareader_with_profile(t, profile, listener.get());
  if (r == nullptr) {
    throw std::runtime_error("could not create reader on '" + topic + "' with QoS profile '" + profile +
                             "' (is the profile in the QoS file?)");
  }
  std::lock_guard<std::mutex> lock(listeners().mutex);
  listeners().readers.emplace_back(r, std::move(listener));
  return r;
}

void deleteWriter(Participant& p, fdds::DataWriter* w) {
  if (w == nullptr) return;
  p.publisher()->delete_datawriter(w);
  std::lock_guard<std::mutex> lock(listeners().mutex);
  auto& v = listeners().writers;
  v.erase(std::remove_if(v.begin(), v.end(), [w](const auto& e) { return e.first == w; }), v.end());
}

void deleteReader(Participant& p, fdds::DataReader* r) {
  if (r == nullptr) return;
  p.subscriber()->delete_datareader(r);
  std::lock_guard<std::mutex> lock(listeners().mutex);
  auto& v = listeners().readers;
  v.erase(std::remove_if(v.begin(), v.end(), [r](const auto& e) { return e.first == r; }), v.end());
}

bool writeSample(fdds::DataWriter* w, void* sample) { return w != nullptr && w->write(sample); }

bool takeSample(fdds::DataReader* r, void* sample, std::int64_t* reception_realtime_ns) {
  if (r == nullptr) return false;
  fdds::SampleInfo info;
  while (r->take_next_sample(sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;  // skip dispose/unregister notifications
    if (reception_realtime_ns != nullptr) *reception_realtime_ns = info.reception_timestamp.to_ns();
    return true;
  }
  return false;
}

void forgetEndpoint(Participant& p, EndpointBase* e) noexcept { p.forget(e); }

}  // namespace detail
}  // namespace toro::dds
