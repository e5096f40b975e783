#include "toro/dds/health.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "toro/core/enum_table.hpp"
#include "toro/core/time.hpp"

namespace toro::dds {

const char* toString(msg::ProcessState s) noexcept {
  return core::enumEntry<msg::PROCESS_STOPPING>(s, {"starting", "running", "degraded", "safe", "stopping"},
                                                "unknown");
}

HealthPublisher::HealthPublisher(Participant& participant, const std::string& process_name,
                                 std::string run_dir)
    : participant_(participant), process_(process_name), run_dir_(std::move(run_dir)) {
  writer_ = participant.makeWriter<msg::ProcessHealth>(topics::kProcessHealth, kHealthProfile);
  sample_.topics().reserve(16);
}

HealthPublisher::~HealthPublisher() = default;

void HealthPublisher::fill(msg::ProcessHealth& h, msg::ProcessState state, std::uint32_t safe_reason,
                           std::uint64_t last_tick, std::uint64_t ticks_processed, StepStats& step_stats,
                           const std::string& message) const {
  h.process(process_.substr(0, 31));
  h.pid(static_cast<int32_t>(getpid()));
  h.state(state);
  h.safe_reason(safe_reason);
  h.last_tick(last_tick);
  h.ticks_processed(ticks_processed);
  const auto s = step_stats.summarize();
  h.step_time_us_p50(s.p50_us);
  h.step_time_us_p99(s.p99_us);
  h.step_time_us_max(step_stats.maxEverUs());
  h.topics().clear();
  for (const EndpointBase* e : participant_.endpoints()) {
    if (e == writer_.get() || h.topics().size() >= 16) continue;
    msg::TopicHealth t;
    t.topic(e->topic().substr(0, 47));
    t.is_reader(e->isReader());
    t.samples(e->stats().samples.load());
    t.deadline_missed(e->stats().deadline_missed.load());
    t.watchdog_expired(e->stats().watchdog_expired.load());
    t.liveliness_lost(e->stats().liveliness_lost.load());
    t.matched(static_cast<uint32_t>(std::max(0, e->stats().matched.load())));
    h.topics().push_back(t);
  }
  h.message(message.substr(0, 127));
}

namespace {
// CPU time of every thread of the process [ns] and its voluntary context switches (a thread blocking:
// waiting for data, a timer or a lock), which count wake-ups independently of the load on the machine.
struct ProcessUsage {
  std::int64_t cpu_ns = 0;
  std::int64_t voluntary_switches = 0;
};
ProcessUsage processUsage() noexcept {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return {};
  auto ns = [](const timeval& t) {
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + static_cast<std::int64_t>(t.tv_usec) * 1000;
  };
  return {ns(u.ru_utime) + ns(u.ru_stime), static_cast<std::int64_t>(u.ru_nvcsw)};
}
}  // namespace

void HealthPublisher::sampleCpu(std::uint64_t ticks_processed, const StepStats& step_stats) noexcept {
  if (ticks_processed == 0) return;
  const ProcessUsage u = processUsage();
  const CpuSample s{u.cpu_ns,
                    u.voluntary_switches,
                    ticks_processed,
                    step_stats.totalNs(),
                    step_stats.totalCpuNs(),
                    step_stats.cpuCount(),
                    step_stats.count()};
  if (!cpu_started_) {
    cpu_started_ = true;
    cpu_first_ = cpu_last_ = s;
  } else if (ticks_processed > cpu_last_.ticks) {
    cpu_last_ = s;
  }
}

HealthPublisher::CpuPerTick HealthPublisher::cpuPerTick() const noexcept {
  CpuPerTick c;
  c.total_s = static_cast<double>(processUsage().cpu_ns) * 1e-9;
  c.ticks = cpu_last_.ticks - cpu_first_.ticks;
  if (c.ticks == 0) return c;
  const auto n = static_cast<double>(c.ticks);
  c.us_per_tick = static_cast<double>(cpu_last_.cpu_ns - cpu_first_.cpu_ns) * 1e-3 / n;
  c.switches_per_tick = static_cast<double>(cpu_last_.switches - cpu_first_.switches) / n;
  c.step_us_per_tick = static_cast<double>(cpu_last_.step_ns - cpu_first_.step_ns) * 1e-3 / n;
  // The sampled steps' mean CPU time (StepStats::kCpuSampleEvery) times the steps of the window.
  if (cpu_last_.step_cpu_count > cpu_first_.step_cpu_count) {
    const double per_step = static_cast<double>(cpu_last_.step_cpu_ns - cpu_first_.step_cpu_ns) /
                            static_cast<double>(cpu_last_.step_cpu_count - cpu_first_.step_cpu_count);
    c.step_cpu_us_per_tick = per_step * static_cast<double>(cpu_last_.steps - cpu_first_.steps) * 1e-3 / n;
  }
  return c;
}

bool HealthPublisher::due() const noexcept {
  return monotonicNs() - last_publish_ns_ >= 100'000'000;
}

void HealthPublisher::update(msg::ProcessState state, std::uint32_t safe_reason, std::uint64_t last_tick,
                             std::uint64_t ticks_processed, StepStats& step_stats,
                             const std::string& message) {
  const std::int64_t now = monotonicNs();
  if (now - last_publish_ns_ < 100'000'000) return;
  last_publish_ns_ = now;
  sampleCpu(ticks_processed, step_stats);
  fill(sample_, state, safe_reason, last_tick, ticks_processed, step_stats, message);
  writer_->write(sample_);
}

std::uint32_t HealthPublisher::readerDeadlineMisses() const {
  std::uint32_t n = 0;
  for (const EndpointBase* e : participant_.endpoints()) {
    if (e->isReader()) n += e->stats().deadline_missed.load();
  }
  return n;
}

void HealthPublisher::writeFinalReport(msg::ProcessState state, std::uint32_t safe_reason,
                                       std::uint64_t last_tick, std::uint64_t ticks_processed,
                                       StepStats& step_stats, const std::string& message) const {
  if (run_dir_.empty()) return;
  msg::ProcessHealth h;
  fill(h, state, safe_reason, last_tick, ticks_processed, step_stats, message);
  const CpuPerTick cpu = cpuPerTick();
  const std::filesystem::path dir = std::filesystem::path(run_dir_) / "health";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const auto tmp = dir / (process_ + ".json.tmp");
  {
    std::ofstream f(tmp);
    f << "{\n  \"process\": \"" << process_ << "\",\n  \"pid\": " << h.pid() << ",\n  \"state\": \""
      << toString(state) << "\",\n  \"safe_reason\": " << safe_reason << ",\n  \"last_tick\": " << last_tick
      << ",\n  \"ticks_processed\": " << ticks_processed
      << ",\n  \"step_time_us_p50\": " << h.step_time_us_p50()
      << ",\n  \"step_time_us_p99\": " << h.step_time_us_p99()
      << ",\n  \"step_time_us_max\": " << h.step_time_us_max()
      << ",\n  \"step_time_us_mean\": " << cpu.step_us_per_tick << ",\n  \"step_cpu_us_per_tick\": ";
    if (cpu.step_cpu_us_per_tick >= 0)
      f << cpu.step_cpu_us_per_tick;
    else
      f << "null";
    f << ",\n  \"cpu_us_per_tick\": " << cpu.us_per_tick << ",\n  \"cpu_ticks\": " << cpu.ticks
      << ",\n  \"voluntary_switches_per_tick\": " << cpu.switches_per_tick
      << ",\n  \"cpu_s_total\": " << cpu.total_s << ",\n  \"message\": \"" << message
      << "\",\n  \"topics\": [";
    for (std::size_t i = 0; i < h.topics().size(); ++i) {
      const auto& t = h.topics()[i];
      f << (i ? "," : "") << "\n    {\"topic\": \"" << t.topic().to_string() << "\", \"role\": \""
        << (t.is_reader() ? "reader" : "writer") << "\", \"samples\": " << t.samples()
        << ", \"deadline_missed\": " << t.deadline_missed()
        << ", \"watchdog_expired\": " << t.watchdog_expired()
        << ", \"liveliness_lost\": " << t.liveliness_lost() << ", \"matched\": " << t.matched() << "}";
    }
    f << "\n  ]\n}\n";
  }
  std::filesystem::rename(tmp, dir / (process_ + ".json"), ec);
}

}  // namespace toro::dds
