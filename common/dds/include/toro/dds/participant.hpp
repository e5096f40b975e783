#pragma once
// toro::dds: the one small API every process uses for Fast DDS.
//
//   Participant p("wbc", domain);                                   // QoS from the XML profiles
//   auto state = p.makeReader<msg::EstimatedState>(topics::kEstimatedState, periodicProfile(mode), &wake);
//   auto cmd   = p.makeWriter<msg::JointCommand>(topics::kJointCommand, periodicProfile(mode));
//
// Deadline-missed, liveliness and matching callbacks become counters (EndpointStats) and an event bit set
// (takeEvents()) that the owning loop polls and acts on; nothing is acted on inside Fast DDS's threads.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <fastdds/dds/topic/TypeSupport.hpp>

#include "toro/core/node_options.hpp"
#include "toro/core/time.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class DomainParticipantListener;
class Publisher;
class Subscriber;
class Topic;
class DataWriter;
class DataReader;
}  // namespace eprosima::fastdds::dds

namespace toro::dds {

/// Wakes a node's loop when any of its readers has data. Shared by several readers.
///
/// Two ways to run the work that data brings:
///  - woken loop (default): notify() wakes waitFor(), the loop's thread takes the samples;
///  - in place (runInPlace): notify() runs the handler on the thread that delivered the data (Fast DDS's
///    receive thread), so a sample costs one thread wake-up instead of two. The handler never runs twice
///    at once; a notify that finds it running leaves a flag, and whoever runs it runs it again before
///    letting go (no notify is lost, no delivering thread ever blocks on it). The loop's own thread still
///    waits in waitFor() (woken by notifyEvent() and its timeout) and does its housekeeping inside
///    exclusive(), which the handler never overlaps.
class Notifier {
 public:
  /// Data arrived. Woken loop: wakes waitFor(). In place: runs the handler now unless it is running (then
  /// its runner runs it again). Real-time safe: no allocation; never blocks (a try-lock).
  void notify() noexcept;
  /// Something other than data (matching, deadline, liveliness): always wakes waitFor(). Real-time safe.
  void notifyEvent() noexcept;
  /// Waits until notify()/notifyEvent() was called since the last wait returned, or the timeout passes, or
  /// shutdown. Blocking by design: this is where a loop idles between ticks, never inside a step.
  bool waitFor(std::chrono::nanoseconds timeout);

  /// Switches to running `handler` in place (see above). `handler` must be real-time safe and must not
  /// call exclusive(). Start-up only (before samples flow matters not: a notify before it woke the loop).
  void runInPlace(std::function<void()> handler);
  /// Back to the woken loop; returns once a handler running in place has finished. Call before the
  /// handler's captures die.
  void stopInPlace();
  /// Runs `f` while the in-place handler does not run, then runs the handler if data came meanwhile. May
  /// block for the length of one handler run. The loop's housekeeping; in woken-loop mode it just runs f.
  template <class F>
  void exclusive(F&& f) {
    {
      std::lock_guard<std::mutex> lock(work_mutex_);
      f();
    }
    runPending();
  }

 private:
  /// Runs the handler while data is pending and nobody else runs it. Never blocks.
  void runPending() noexcept;

  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t generation_ = 0;
  std::uint64_t seen_ = 0;

  std::mutex work_mutex_;  // held while the handler or exclusive() runs
  std::function<void()> handler_;
  std::atomic<bool> in_place_{false};
  std::atomic<bool> pending_{false};
};

/// Event bits reported by an endpoint since the last takeEvents().
enum EndpointEvent : std::uint32_t {
  kEventDeadlineMissed = 1u << 0,
  kEventLivelinessLost = 1u << 1,    // reader: a matched writer stopped being alive; writer: own lease lost
  kEventLivelinessGained = 1u << 2,
  kEventMatched = 1u << 3,
  kEventUnmatched = 1u << 4,
};

struct EndpointStats {
  std::atomic<std::uint64_t> samples{0};          // taken (reader) / written (writer)
  std::atomic<std::uint32_t> deadline_missed{0};  // deadline-missed events (DDS, or livenessBound), total
  std::atomic<std::uint32_t> watchdog_expired{0}; // application watchdog on header ticks, total (owner counts)
  std::atomic<std::uint32_t> liveliness_lost{0};
  std::atomic<std::int32_t> matched{0};           // current matched remote endpoints
  std::atomic<std::uint32_t> events{0};           // EndpointEvent bits not yet taken
};

class EndpointBase {
 public:
  EndpointBase(std::string topic, bool is_reader) : topic_(std::move(topic)), is_reader_(is_reader) {}
  virtual ~EndpointBase() = default;
  EndpointBase(const EndpointBase&) = delete;
  EndpointBase& operator=(const EndpointBase&) = delete;

  const std::string& topic() const noexcept { return topic_; }
  bool isReader() const noexcept { return is_reader_; }
  EndpointStats& stats() noexcept { return stats_; }
  const EndpointStats& stats() const noexcept { return stats_; }
  /// Event bits since the last call, cleared atomically; with a liveness bound, first raises
  /// kEventDeadlineMissed (and counts deadline_missed) for every whole bound without a sample since the
  /// last one. Real-time safe: no allocation, no loop, one clock read.
  std::uint32_t takeEvents() noexcept {
    if (bound_ns_ > 0) checkBound();
    return stats_.events.exchange(0, std::memory_order_acq_rel);
  }
  /// Supervises this endpoint in the application instead of with the DDS deadline QoS (see
  /// livenessBound): a deadline miss for every `bound` without a sample taken (reader) or written
  /// (writer), counted from the first one, as DDS's deadline timer starts with the first sample. The
  /// misses are found when takeEvents() runs (the loop's housekeeping). 0 = none. Start-up only.
  void setLivenessBound(std::chrono::nanoseconds bound) noexcept { bound_ns_ = bound.count(); }
  std::chrono::nanoseconds livenessBound() const noexcept { return std::chrono::nanoseconds(bound_ns_); }

 protected:
  /// A sample was taken or written: the bound runs from now. Real-time safe (one clock read when bounded).
  void noteSample() noexcept {
    stats_.samples.fetch_add(1, std::memory_order_relaxed);
    if (bound_ns_ > 0) due_ns_.store(monotonicNs() + bound_ns_, std::memory_order_relaxed);
  }

  std::string topic_;
  bool is_reader_;
  EndpointStats stats_;

 private:
  void checkBound() noexcept;

  std::int64_t bound_ns_ = 0;
  std::atomic<std::int64_t> due_ns_{0};  // when the next miss is due; 0 = no sample yet
};

/// The liveness bound the application checks on the endpoints of QoS profile `profile` (0 = none; the
/// DDS deadline QoS does it). Lockstep's periodic topics: 1 s, in place of a DDS deadline, whose timer
/// Fast DDS 2.9.1 re-arms on every sample sent or received, waking its event thread each time (about 14
/// thread wake-ups and 10-20 % of the chain's CPU per tick, test/bench/PROFILE.md). In lockstep a miss
/// only says that a process hangs (a tick may take long there legitimately); realtime keeps the 10 ms
/// DDS deadline, the production supervision. Applied by Participant::makeWriter/makeReader.
std::chrono::nanoseconds livenessBound(const std::string& profile) noexcept;

class Participant;

namespace detail {
eprosima::fastdds::dds::DataWriter* createWriter(Participant& p, const std::string& topic,
                                                 eprosima::fastdds::dds::TypeSupport type,
                                                 const std::string& profile, EndpointBase& owner);
eprosima::fastdds::dds::DataReader* createReader(Participant& p, const std::string& topic,
                                                 eprosima::fastdds::dds::TypeSupport type,
                                                 const std::string& profile, EndpointBase& owner,
                                                 Notifier* notifier);
void deleteWriter(Participant& p, eprosima::fastdds::dds::DataWriter* w);
void deleteReader(Participant& p, eprosima::fastdds::dds::DataReader* r);
bool writeSample(eprosima::fastdds::dds::DataWriter* w, void* sample);
bool takeSample(eprosima::fastdds::dds::DataReader* r, void* sample, std::int64_t* reception_realtime_ns);
void forgetEndpoint(Participant& p, EndpointBase* e) noexcept;
}  // namespace detail

/// Maps a generated message type to its generated PubSubType (specialised in toro/dds/types.hpp).
template <class Msg>
struct TypeSupportOf;

template <class Msg>
class Writer final : public EndpointBase {
 public:
  Writer(Participant& p, const std::string& topic, const std::string& profile)
      : EndpointBase(topic, false), participant_(p) {
    writer_ = detail::createWriter(p, topic, eprosima::fastdds::dds::TypeSupport(new typename TypeSupportOf<Msg>::type()),
                                   profile, *this);
  }
  ~Writer() override {
    detail::forgetEndpoint(participant_, this);
    detail::deleteWriter(participant_, writer_);
  }

  /// Publishes one sample. Real-time path: serialisation into preallocated history, no allocation for
  /// bounded types once the history is warm; returns false on failure (counted by the caller).
  bool write(Msg& sample) noexcept {
    const bool ok = detail::writeSample(writer_, &sample);
    if (ok) noteSample();
    return ok;
  }
  int matched() const noexcept { return stats_.matched.load(std::memory_order_relaxed); }

 private:
  Participant& participant_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

template <class Msg>
class Reader final : public EndpointBase {
 public:
  Reader(Participant& p, const std::string& topic, const std::string& profile, Notifier* notifier)
      : EndpointBase(topic, true), participant_(p) {
    reader_ = detail::createReader(p, topic, eprosima::fastdds::dds::TypeSupport(new typename TypeSupportOf<Msg>::type()),
                                   profile, *this, notifier);
  }
  ~Reader() override {
    detail::forgetEndpoint(participant_, this);
    detail::deleteReader(participant_, reader_);
  }

  /// Takes the next valid sample into `out` (whose sequences should have capacity reserved at start-up so
  /// deserialisation does not allocate). Returns false when none is left. Never blocks.
  /// `reception_realtime_ns`, if given, gets the time Fast DDS received the sample (its reception
  /// timestamp: CLOCK_REALTIME [ns] when this process's receive thread took it off the transport).
  bool take(Msg& out, std::int64_t* reception_realtime_ns = nullptr) noexcept {
    const bool ok = detail::takeSample(reader_, &out, reception_realtime_ns);
    if (ok) noteSample();
    return ok;
  }
  int matched() const noexcept { return stats_.matched.load(std::memory_order_relaxed); }

 private:
  Participant& participant_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

/// The environment variable naming a participant's DDS Security folder (set by toro_launch with
/// `--set security=on`); unset or empty = an open participant, exactly as without security.
inline constexpr const char* kSecurityDirEnv = "TORO_DDS_SECURITY_DIR";

/// The files of one identity's DDS Security folder, as deploy/security/make_security.sh writes them.
inline constexpr const char* kSecurityFiles[] = {"identity_ca.pem",    "cert.pem",       "key.pem",
                                                 "permissions_ca.pem", "governance.p7s", "permissions.p7s"};

/// The environment variables choosing how a participant discovers the others (set by toro_launch from
/// the profile's `discovery`, `discovery_address` and `discovery_port`): kDiscoveryEnv unset, empty or
/// "local" = the "toro_participant" profile (one machine: UDP on loopback, unicast
/// initial peers); "server" = the "toro_participant_net" profile (the stack across machines: UDPv4 only)
/// as a client of the Fast DDS Discovery Server(s) in kDiscoveryServerEnv ("ADDRESS:PORT", several
/// separated by ';', the position being the server id as for Fast DDS's ROS_DISCOVERY_SERVER).
inline constexpr const char* kDiscoveryEnv = "TORO_DDS_DISCOVERY";
inline constexpr const char* kDiscoveryServerEnv = "TORO_DDS_DISCOVERY_SERVER";

/// One DomainParticipant per process, created from the "toro_participant" XML profile (or
/// "toro_participant_net" with discovery through a server, see kDiscoveryEnv).
class Participant {
 public:
  /// Loads the QoS profiles (qos_file, else $FASTRTPS_DEFAULT_PROFILES_FILE, else the repository's
  /// deploy/qos/toro_qos.xml) and creates the participant. `security_dir`: the folder with this
  /// participant's DDS Security credentials (kSecurityFiles); nullopt = $TORO_DDS_SECURITY_DIR; empty = none
  /// (open participant). With a folder the participant authenticates (PKI-DH), is access-controlled
  /// (Access-Permissions) and encrypts (AES-GCM-GMAC) as the folder's governance says. Discovery as
  /// kDiscoveryEnv says. Throws std::runtime_error naming the file, profile, environment variable or
  /// security folder on failure. Start-up only.
  Participant(const std::string& name, int domain, const std::string& qos_file = "",
              eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr,
              const std::optional<std::string>& security_dir = std::nullopt);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  template <class Msg>
  std::unique_ptr<Writer<Msg>> makeWriter(const std::string& topic, const std::string& profile) {
    auto w = std::make_unique<Writer<Msg>>(*this, topic, profile);
    w->setLivenessBound(livenessBound(profile));
    endpoints_.push_back(w.get());
    return w;
  }
  template <class Msg>
  std::unique_ptr<Reader<Msg>> makeReader(const std::string& topic, const std::string& profile,
                                          Notifier* notifier = nullptr) {
    auto r = std::make_unique<Reader<Msg>>(*this, topic, profile, notifier);
    r->setLivenessBound(livenessBound(profile));
    endpoints_.push_back(r.get());
    return r;
  }

  /// Every endpoint made by this participant, in creation order (for health reports). Endpoints must be
  /// destroyed before the participant.
  const std::vector<EndpointBase*>& endpoints() const noexcept { return endpoints_; }
  void forget(EndpointBase* e) noexcept;

  const std::string& name() const noexcept { return name_; }
  int domain() const noexcept { return domain_; }
  /// The DDS Security folder in use, empty for an open participant.
  const std::string& securityDir() const noexcept { return security_dir_; }
  eprosima::fastdds::dds::DomainParticipant* native() noexcept { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() noexcept { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() noexcept { return subscriber_; }
  /// The topic of that name, created (and its type registered) on first use.
  eprosima::fastdds::dds::Topic* topic(const std::string& name, eprosima::fastdds::dds::TypeSupport& type);

 private:
  std::string name_;
  int domain_;
  std::string security_dir_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::vector<eprosima::fastdds::dds::Topic*> topics_;
  std::vector<EndpointBase*> endpoints_;
};

/// The XML profile name of 1 kHz control topics in a mode ("lockstep.periodic" / "realtime.periodic").
const char* periodicProfile(RunMode mode) noexcept;
inline constexpr const char* kHealthProfile = "health";
inline constexpr const char* kOperatorProfile = "operator";

/// Resolves the QoS XML path as Participant does (for tools that print it).
std::string resolveQosFile(const std::string& qos_file);

}  // namespace toro::dds
