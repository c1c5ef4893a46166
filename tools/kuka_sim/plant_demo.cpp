// Smoke run of the kuka_sim plant: the tip on the pad at the task's force, then a slide by
// turning joint 1, on a pulsing pad (the paper's 3 mm at 1 Hz). Prints the true and sensed
// forces once per 0.5 s and the speed against real time. Usage: kuka_sim_plant_demo [model]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>

#include "config/task.hpp"
#include "tools/kuka_sim/plant.hpp"

namespace {

constexpr double kPulseAmplitude = 0.003;  // [m] the paper's non-static case
constexpr double kPressDepth = 0.0043;     // [m] about 3 N on the default pad
constexpr double kPressTime = 1.0;         // [s]
constexpr double kSlideRate = 0.04;        // [rad/s] joint 1, about 2 cm/s at the tip
constexpr double kDuration = 6.0;          // [s]
constexpr double kPrintPeriod = 0.1;       // [s]

}  // namespace

int main(int argc, char** argv) {
  try {
    kuka_sim::SurfaceParams surface;
    surface.pulse_amplitude = kPulseAmplitude;
    kuka_sim::Plant plant{argc > 1 ? argv[1] : SOFTMPC_KUKA_SIM_MODEL, surface};
    const auto& p = config::contact::kPoint;
    const double r = config::robot::kTool.tip_radius;
    const kuka_sim::JointVector q0 =
        plant.postureForTip({p.x, p.y, p.z + r}, config::task::kNominalPosture);
    plant.reset(q0);
    kuka_sim::PlantCommand cmd;
    cmd.mode = kuka_sim::ControlMode::kPosition;
    cmd.q_cmd = q0;
    const int n = static_cast<int>(std::lround(kDuration / kuka_sim::Plant::kDt));
    const int print_every = static_cast<int>(std::lround(kPrintPeriod / kuka_sim::Plant::kDt));
    std::printf("t[s]  pad[mm]  d[mm]  Fn_true[N]  Ft_true[N]  Fz_untared[N]  sticking\n");
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < n; ++k) {
      const double t = k * kuka_sim::Plant::kDt;
      cmd.pad_offset = kPressDepth * std::min(t / kPressTime, 1.0);
      cmd.q_cmd[0] = q0[0] + (t > kPressTime ? kSlideRate * (t - kPressTime) : 0.0);
      const kuka_sim::PlantOutput& out = plant.step(cmd);
      if (k % print_every == 0) {
        const auto& rot = out.ft_rotation;
        const double fz =
            rot[6] * out.ft_force[0] + rot[7] * out.ft_force[1] + rot[8] * out.ft_force[2];
        std::printf("%5.2f  %7.3f  %5.2f  %10.3f  %10.3f  %12.3f  %d\n", out.time,
                    1e3 * out.truth.pad_position, 1e3 * out.truth.indentation,
                    out.truth.normal_force, out.truth.tangential_force, fz,
                    out.truth.sticking ? 1 : 0);
      }
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("simulated %.1f s in %.3f s wall: %.0fx real time\n", kDuration, wall,
                kDuration / wall);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kuka_sim_plant_demo: %s\n", e.what());
    return 1;
  }
}
