// drive_emulator's fault commands and --set settings. Start-up (and the rare control-socket command):
// allocates, throws std::invalid_argument naming the input and the problem.
#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "toro/hw_bridge/drive_emulator.hpp"

namespace toro::hw_bridge {

FaultCommand parseFault(const std::string& text, const canopen::BusPlan& plan) {
  std::string t = text;
  std::replace(t.begin(), t.end(), ':', ' ');
  std::istringstream is(t);
  std::string kind, bus;
  is >> kind >> bus;
  FaultCommand f;
  if (kind == "drive_fault")
    f.kind = FaultCommand::kDriveFault;
  else if (kind == "heartbeat_stop")
    f.kind = FaultCommand::kHeartbeatStop;
  else if (kind == "heartbeat_resume")
    f.kind = FaultCommand::kHeartbeatResume;
  else if (kind == "bus_off")
    f.kind = FaultCommand::kBusOff;
  else if (kind == "bus_on")
    f.kind = FaultCommand::kBusOn;
  else
    throw std::invalid_argument("fault '" + text + "': unknown command '" + kind +
                                "' (drive_fault, heartbeat_stop, heartbeat_resume, bus_off, bus_on)");
  bool found = false;
  for (std::size_t b = 0; b < plan.buses.size(); ++b) {
    if (plan.buses[b].name == bus || plan.buses[b].interface == bus) f.bus = b, found = true;
  }
  if (!found) throw std::invalid_argument("fault '" + text + "': no bus '" + bus + "' in " + plan.sourceFile);
  if (f.kind == FaultCommand::kBusOff || f.kind == FaultCommand::kBusOn) return f;
  if (!(is >> f.node)) throw std::invalid_argument("fault '" + text + "': expected a node id after the bus");
  bool has_node = false;
  for (const auto& d : plan.buses[f.bus].drives) has_node |= d.nodeId == f.node;
  for (const auto& s : plan.buses[f.bus].sensors) has_node |= s.nodeId == f.node;
  if (!has_node) {
    throw std::invalid_argument("fault '" + text + "': bus '" + plan.buses[f.bus].name + "' has no node " +
                                std::to_string(f.node));
  }
  std::string code;
  if (is >> code) {
    if (f.kind != FaultCommand::kDriveFault)
      throw std::invalid_argument("fault '" + text + "': unexpected '" + code + "'");
    std::size_t used = 0;
    unsigned long v = 0;
    try {
      v = std::stoul(code, &used, 0);
    } catch (...) {
      used = 0;
    }
    if (used != code.size() || v == 0 || v > 0xFFFF) {
      throw std::invalid_argument("fault '" + text + "': error code '" + code + "' is not in 1..0xFFFF");
    }
    f.code = static_cast<uint16_t>(v);
  }
  return f;
}

EmulatorSettings emulatorSettingsFrom(const NodeOptions& o, const canopen::BusPlan& plan) {
  EmulatorSettings s;
  Settings settings("drive_emulator");
  settings.text("physics", [&s](const std::string& v) { s.physics = v; })
      .choice("plant", {"bullet", "placeholder"},
              [&s](const std::string& v) { s.placeholder = v == "placeholder"; })
      .number("sync_gather_us", 50, 5000, "us",
              [&s](double v) { s.sync_gather_ns = static_cast<std::int64_t>(v * 1e3); })
      .text("fault", [&s, &plan](const std::string& value) {
        const auto at = value.rfind('@');
        if (at == std::string::npos)
          throw std::invalid_argument("--set fault=" + value + ": expected CMD@SECONDS");
        FaultCommand f = parseFault(value.substr(0, at), plan);
        const std::optional<double> t = parseFiniteNumber(value.substr(at + 1));
        if (!t || *t < 0) {
          throw std::invalid_argument("--set fault=" + value + ": time after '@' must be seconds >= 0");
        }
        f.at_s = *t;
        s.scheduled.push_back(f);
      });
  settings.apply(o.extra);
  return s;
}

}  // namespace toro::hw_bridge
