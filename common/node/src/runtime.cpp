#include "toro/node/runtime.hpp"

#include <sys/mman.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <stdexcept>

#include "toro/core/shutdown.hpp"

namespace toro::node {

Runtime::Runtime(const NodeOptions& options) : options_(options) {
  step_stats_.setCpuClockOverheadNs(measureThreadCpuClockOverheadNs());
  participant_ = std::make_unique<dds::Participant>(options.process_name, options.domain, options.qos_file);
  health_ = std::make_unique<dds::HealthPublisher>(*participant_, options.process_name, options.run_dir);
  operator_reader_ = participant_->makeReader<msg::OperatorRequest>(dds::topics::kOperatorRequest,
                                                                    dds::kOperatorProfile, &notifier_);
}

Runtime::~Runtime() {
  operator_reader_.reset();
  health_.reset();
  participant_.reset();
}

void Runtime::pollOperatorRequests(const std::function<void(const msg::OperatorRequest&)>& handle) {
  while (operator_reader_->take(request_)) {
    const std::string target = request_.target().to_string();
    if (!target.empty() && target != options_.process_name) continue;
    if (request_.command() == msg::OP_STOP) requestShutdown();
    handle(request_);
  }
}

void Runtime::publishHealth(msg::ProcessState state, std::uint32_t safe_reason, std::uint64_t last_tick,
                            std::uint64_t ticks_processed, const std::string& message) {
  health_->update(state, safe_reason, last_tick, ticks_processed, step_stats_, message);
}

void Runtime::finish(msg::ProcessState state, std::uint32_t safe_reason, std::uint64_t last_tick,
                     std::uint64_t ticks_processed, const std::string& message) {
  health_->writeFinalReport(state, safe_reason, last_tick, ticks_processed, step_stats_, message);
}

namespace {
// TORO_MLOCKALL=1 (set by toro_launch from a profile's scheduling.mlockall; mlockall does not survive
// exec, so the launcher cannot do it for us): lock the current and future pages so that the control
// loop never takes a major page fault. A refusal is a warning; the process goes on unlocked.
void lockMemoryIfRequested(const std::string& process_name) {
  const char* request = std::getenv("TORO_MLOCKALL");
  if (request == nullptr || std::strcmp(request, "1") != 0) return;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int err = errno;
    std::cerr << process_name << ": warning: TORO_MLOCKALL=1 but mlockall(MCL_CURRENT|MCL_FUTURE) failed: "
              << std::strerror(err)
              << (err == ENOMEM || err == EPERM ? " (needs root, CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK)"
                                                : "")
              << "; memory stays pageable" << std::endl;
    return;
  }
  std::cerr << process_name << ": memory locked (mlockall, TORO_MLOCKALL=1)" << std::endl;
}
}  // namespace

int runMain(const std::string& process_name, int argc, char** argv, bool is_bridge,
            const std::function<int(const NodeOptions&)>& body) {
  installShutdownHandlers();
  lockMemoryIfRequested(process_name);
  std::optional<NodeOptions> options;
  try {
    options = parseNodeOptions(process_name, argc, argv, is_bridge);
  } catch (const std::invalid_argument& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  if (!options) return 0;  // --help
  try {
    return body(*options);
  } catch (const std::invalid_argument& e) {
    std::cerr << process_name << ": bad input: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << process_name << ": fatal: " << e.what() << "\n";
    return 1;
  }
}

namespace {
template <class... Seq>
void reserveAll(Seq&... s) {
  (s.reserve(msg::MAX_JOINTS), ...);
}
}  // namespace

void reserveJointSequences(msg::RobotState& s) {
  reserveAll(s.joint_position(), s.joint_velocity(), s.joint_torque());
}
void reserveJointSequences(msg::EstimatedState& s) {
  reserveAll(s.joint_position(), s.joint_velocity());
}
void reserveJointSequences(msg::PlannerCommand& s) {
  reserveAll(s.joint_position_ref(), s.joint_velocity_ref());
}
void reserveJointSequences(msg::MotionCommand& s) {
  reserveAll(s.joint_position_cmd(), s.joint_velocity_cmd());
}
void reserveJointSequences(msg::JointCommand& s) {
  reserveAll(s.torque(), s.damping());
}
void reserveJointSequences(msg::WbcStatus& s) {
  reserveAll(s.torque_saturated());
}

}  // namespace toro::node
