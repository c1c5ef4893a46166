// sysid: identifies the pad from firmware logs (paper section VI-B). The `probe` task's log
// gives E (and the true first-contact height) by the Hertz law, the `slide` task's log mu and
// k_d by the friction law; it prints the estimates with 95 % intervals and R^2, a block to
// paste into config/config.hpp (config::contact), and with --json a summary.
//
//   sysid --probe PROBE.csv [--slide SLIDE.csv] [--json PATH]
//
// The tip radius and the Poisson ratio are not identified: config::robot's tip and
// config::contact::kPoisson (the paper's assumption too). Without --probe the friction fit
// uses config::contact::kYoungModulus for the contact size.

#include <cstdio>
#include <string>

#include "config/config.hpp"
#include "tools/sysid/fit.hpp"
#include "tools/sysid/log_samples.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitError = 1;
constexpr int kExitUsage = 2;

const char* kUsage =
    "usage: sysid --probe PROBE.csv [--slide SLIDE.csv] [--json PATH]\n"
    "  PROBE.csv, SLIDE.csv: firmware --log files of the probe and slide tasks\n";

void printEstimate(const char* name, const sysid::Estimate& e, double scale, const char* unit) {
  std::printf("  %-4s = %.6g +- %.3g %s (95 %%)\n", name, e.value * scale, e.half_width * scale,
              unit);
}

}  // namespace

int main(int argc, char** argv) {
  std::string probe_path, slide_path, json_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("%s", kUsage);
      return kExitOk;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "sysid: %s needs a value\n%s", a.c_str(), kUsage);
      return kExitUsage;
    }
    if (a == "--probe") {
      probe_path = argv[++i];
    } else if (a == "--slide") {
      slide_path = argv[++i];
    } else if (a == "--json") {
      json_path = argv[++i];
    } else {
      std::fprintf(stderr, "sysid: unknown option %s\n%s", a.c_str(), kUsage);
      return kExitUsage;
    }
  }
  if (probe_path.empty() && slide_path.empty()) {
    std::fprintf(stderr, "%s", kUsage);
    return kExitUsage;
  }
  const double R = config::robot::kTool.tip_radius;
  const double nu = config::contact::kPoisson;
  const config::Vec3 normal = config::contact::kNormal;
  const std::array<double, 3> n{normal.x, normal.y, normal.z};

  sysid::HertzFit hertz;
  double E = config::contact::kYoungModulus;
  if (!probe_path.empty()) {
    sysid::LogColumns log;
    if (const std::string error = sysid::readFirmwareLog(probe_path, log); !error.empty()) {
      std::fprintf(stderr, "sysid: %s\n", error.c_str());
      return kExitError;
    }
    hertz = sysid::fitHertz(sysid::indentationSamples(log, n), R, nu);
    if (hertz.status != sysid::FitStatus::kOk) {
      std::fprintf(stderr, "sysid: the Hertz fit of %s failed: %s\n", probe_path.c_str(),
                   sysid::toString(hertz.status));
      return kExitError;
    }
    E = hertz.young_modulus.value;
    std::printf("indentation (%s): %d samples in contact, R^2 = %.4f, rms %.3g mm\n",
                probe_path.c_str(), hertz.samples, hertz.r_squared, 1e3 * hertz.rms);
    printEstimate("E", hertz.young_modulus, 1e-3, "kPa");
    printEstimate("d0", hertz.offset, 1e3, "mm (indentation before contact was detected)");
    printEstimate("c", hertz.compliance, 1e6, "um/N (the mount's compliance)");
  }
  sysid::FrictionFit friction;
  if (!slide_path.empty()) {
    sysid::LogColumns log;
    if (const std::string error = sysid::readFirmwareLog(slide_path, log); !error.empty()) {
      std::fprintf(stderr, "sysid: %s\n", error.c_str());
      return kExitError;
    }
    friction = sysid::fitFriction(sysid::slidingSamples(log, n), R, nu, E);
    if (friction.status != sysid::FitStatus::kOk) {
      std::fprintf(stderr, "sysid: the friction fit of %s failed: %s\n", slide_path.c_str(),
                   sysid::toString(friction.status));
      return kExitError;
    }
    std::printf("sliding (%s): %d samples, %d down-weighted, R^2 = %.4f, rms %.3g N\n",
                slide_path.c_str(), friction.samples, friction.downweighted, friction.r_squared,
                friction.rms);
    printEstimate("mu", friction.mu, 1.0, "");
    printEstimate("k_d", friction.k_d, 1.0, "N s/m");
  }

  std::printf("\n// config/config.hpp, namespace config::contact (identified by tools/sysid)\n");
  if (!probe_path.empty()) {
    std::printf("inline constexpr double kYoungModulus = %.6g;  ///< [Pa] +- %.3g, R^2 %.4f\n",
                hertz.young_modulus.value, hertz.young_modulus.half_width, hertz.r_squared);
  }
  if (!slide_path.empty()) {
    std::printf("inline constexpr double kFriction = %.6g;  ///< [-] +- %.3g, R^2 %.4f\n",
                friction.mu.value, friction.mu.half_width, friction.r_squared);
    std::printf("inline constexpr double kDamping = %.6g;  ///< [N s/m] +- %.3g\n",
                friction.k_d.value, friction.k_d.half_width);
  }

  if (!json_path.empty()) {
    std::FILE* f = std::fopen(json_path.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "sysid: cannot write %s\n", json_path.c_str());
      return kExitError;
    }
    std::fprintf(f, "{");
    if (!probe_path.empty()) {
      std::fprintf(f,
                   "\"hertz\": {\"young_modulus_pa\": %.9g, \"young_modulus_ci95\": %.6g, "
                   "\"offset_m\": %.9g, \"offset_ci95\": %.6g, \"compliance_m_per_n\": %.6g, "
                   "\"compliance_ci95\": %.6g, \"r_squared\": %.6f, \"rms_m\": %.6g, "
                   "\"samples\": %d}",
                   hertz.young_modulus.value, hertz.young_modulus.half_width, hertz.offset.value,
                   hertz.offset.half_width, hertz.compliance.value, hertz.compliance.half_width,
                   hertz.r_squared, hertz.rms, hertz.samples);
    }
    if (!slide_path.empty()) {
      std::fprintf(f,
                   "%s\"friction\": {\"mu\": %.9g, \"mu_ci95\": %.6g, \"k_d\": %.9g, "
                   "\"k_d_ci95\": %.6g, \"r_squared\": %.6f, \"rms_n\": %.6g, \"samples\": %d, "
                   "\"downweighted\": %d}",
                   probe_path.empty() ? "" : ", ", friction.mu.value, friction.mu.half_width,
                   friction.k_d.value, friction.k_d.half_width, friction.r_squared, friction.rms,
                   friction.samples, friction.downweighted);
    }
    std::fprintf(f, "}\n");
    std::fclose(f);
  }
  return kExitOk;
}
