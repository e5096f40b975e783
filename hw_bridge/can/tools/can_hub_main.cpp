// toro_can_hub: runs the medium of one user-space CAN bus until SIGINT/SIGTERM.
// Usage: toro_can_hub <bus-name> [--run-dir DIR] [--nominal BIT/S] [--data BIT/S]
//                                 [--drop-every N] [--drop-prob P] [--seed S] [--delay-us US]
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

#include "toro_can/userspace_bus.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) {
  g_stop = 1;
}

unsigned long long parseUnsigned(const std::string& flag, const char* v) {
  char* end = nullptr;
  const unsigned long long x = std::strtoull(v, &end, 10);
  if (!end || *end || v[0] == '-') {
    std::cerr << "toro_can_hub: " << flag << ": '" << v << "' is not a non-negative integer\n";
    std::exit(2);
  }
  return x;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]).rfind("--", 0) == 0) {
    std::cerr << "usage: toro_can_hub <bus-name> [--run-dir DIR] [--nominal BIT/S] [--data BIT/S] "
                 "[--drop-every N] [--drop-prob P] [--seed S] [--delay-us US]\n";
    return 2;
  }
  toro::can::BusConfig cfg;
  cfg.kind = toro::can::BusConfig::Kind::kUserSpace;
  cfg.name = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) {
      std::cerr << "toro_can_hub: " << flag << " needs a value\n";
      return 2;
    }
    const char* v = argv[++i];
    if (flag == "--run-dir")
      cfg.runDir = v;
    else if (flag == "--nominal")
      cfg.nominalBitrate = static_cast<uint32_t>(parseUnsigned(flag, v));
    else if (flag == "--data")
      cfg.dataBitrate = static_cast<uint32_t>(parseUnsigned(flag, v));
    else if (flag == "--drop-every")
      cfg.faults.dropEveryNth = static_cast<uint32_t>(parseUnsigned(flag, v));
    else if (flag == "--seed")
      cfg.faults.seed = parseUnsigned(flag, v);
    else if (flag == "--delay-us")
      cfg.faults.extraDelay = std::chrono::microseconds(parseUnsigned(flag, v));
    else if (flag == "--drop-prob") {
      char* end = nullptr;
      const double p = std::strtod(v, &end);
      if (!end || *end || !(p >= 0.0 && p <= 1.0)) {
        std::cerr << "toro_can_hub: --drop-prob: '" << v << "' is not a probability in [0, 1]\n";
        return 2;
      }
      cfg.faults.dropProbability = p;
    } else {
      std::cerr << "toro_can_hub: unknown flag " << flag << "\n";
      return 2;
    }
  }
  if (cfg.nominalBitrate == 0 || cfg.dataBitrate == 0) {
    std::cerr << "toro_can_hub: bitrates must be > 0\n";
    return 2;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    toro::can::UserSpaceBusHub hub(cfg);
    hub.start();
    std::cout << "toro_can_hub: serving " << toro::can::hubAddressDescription(cfg.name, cfg.runDir) << " at "
              << cfg.nominalBitrate << "/" << cfg.dataBitrate << " bit/s" << std::endl;
    while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    hub.stop();
    const auto s = hub.stats();
    std::cout << "toro_can_hub: frames on bus " << s.framesOnBus << ", delivered " << s.framesDelivered
              << ", dropped " << s.framesDropped << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "toro_can_hub: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
