// A 1 kHz C++ controller on the ssm safety service: what an integrator
// copies. Reads a task file, runs it through libssm_client (which follows
// the law, executes the stops the service commands, rests, restarts, and
// stops on its own when commands stop coming), and prints one JSON line.
//
//   controller TASK_FILE [PREFIX] [TIMEOUT_S]
//
// Task file (what `ssm task --out FILE` writes): the first line is
// `dof leg_duration_s`, then one waypoint per line (dof joint positions in
// rad), the start pose first; lines starting with '#' are comments.
//
// Build (see README.md here), from the repository root:
//   g++ -std=c++17 -O2 -I client/include client/examples/cpp/controller.cpp
//       target/debug/libssm_client.a -lpthread -ldl -lm -lrt -o controller
#include "ssm_client.h"

#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

static bool read_task(const char* file, uint32_t& dof, double& leg, std::vector<double>& w) {
  std::ifstream in(file);
  std::string line;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    if (!header) { header = static_cast<bool>(s >> dof >> leg); continue; }
    for (double x; s >> x;) w.push_back(x);
  }
  return header && dof > 0 && w.size() % dof == 0;
}

static double pct(const std::vector<double>& v, double q) {
  return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

int main(int argc, char** argv) {
  if (argc < 2) { std::fprintf(stderr, "usage: %s TASK_FILE [PREFIX] [TIMEOUT_S]\n", argv[0]); return 2; }
  const char* prefix = argc > 2 ? argv[2] : "";
  const double timeout_s = argc > 3 ? std::atof(argv[3]) : 60.0;
  uint32_t dof = 0;
  double leg = 0.0;
  std::vector<double> waypoints;
  if (!read_task(argv[1], dof, leg, waypoints)) { std::fprintf(stderr, "bad task file %s\n", argv[1]); return 2; }

  SsmController* ctl = nullptr;
  if (ssm_controller_open(prefix, nullptr, &ctl) != SSM_STATUS_OK) {
    std::fprintf(stderr, "open: %s\n", ssm_last_open_error());
    return 2;
  }
  SsmStatus s = ssm_controller_set_task(ctl, waypoints.data(), waypoints.size() / dof, dof, leg);
  if (s != SSM_STATUS_OK) { std::fprintf(stderr, "task: %s\n", ssm_controller_last_error(ctl)); return 2; }

  std::vector<double> cost_us;  // reserved before the loop: no allocation in it
  cost_us.reserve(static_cast<size_t>(timeout_s * 1000.0) + 1000);
  SsmSetpoint sp{};
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  const uint64_t end_ns = ssm_monotonic_ns() + static_cast<uint64_t>(timeout_s * 1e9);
  for (;;) {
    next.tv_nsec += 1000000;  // 1 kHz, absolute deadlines: no drift
    if (next.tv_nsec >= 1000000000) { next.tv_nsec -= 1000000000; ++next.tv_sec; }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    const uint64_t now = ssm_monotonic_ns();
    s = ssm_controller_tick(ctl, now, nullptr, nullptr, &sp);  // no robot: report the setpoint
    cost_us.push_back((ssm_monotonic_ns() - now) * 1e-3);
    if (s != SSM_STATUS_OK) {  // a real robot: command its own safe stop here
      std::fprintf(stderr, "tick: %s: %s\n", ssm_error_message(s), ssm_controller_last_error(ctl));
      break;
    }
    // A real robot: send sp.q, sp.qd, sp.qdd (sp.dof joints) to the joint interface here.
    if (sp.finished || now >= end_ns) break;
    const uint64_t next_ns = static_cast<uint64_t>(next.tv_sec) * 1000000000ull + next.tv_nsec;
    if (next_ns + 1000000 < now) clock_gettime(CLOCK_MONOTONIC, &next);  // fell behind: resync
  }

  SsmStats st{};
  ssm_controller_stats(ctl, &st);
  ssm_controller_close(ctl);
  std::sort(cost_us.begin(), cost_us.end());
  std::printf(
      "{\"finished\": %s, \"task_time_s\": %.3f, \"stops_executed\": %u, \"watchdog_stops\": %u, "
      "\"unplanned_stops\": %u, \"ticks\": %zu, \"tick_us\": {\"p50\": %.2f, \"p99\": %.2f, "
      "\"p999\": %.2f, \"max\": %.2f}, \"round_trip_us\": {\"p50\": %.1f, \"p99\": %.1f, \"max\": %.1f}}\n",
      sp.finished ? "true" : "false", sp.finished ? st.last_task_time_s : -1.0, st.stops,
      st.watchdog_stops, st.unplanned_stops, cost_us.size(), pct(cost_us, 0.5), pct(cost_us, 0.99),
      pct(cost_us, 0.999), cost_us.empty() ? 0.0 : cost_us.back(), st.round_trip_p50_us,
      st.round_trip_p99_us, st.round_trip_max_us);
  return sp.finished ? 0 : 1;
}
