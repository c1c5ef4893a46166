// sysid: identifies the pad from firmware logs (paper section VI-B). The `probe` task's log
// gives E (and the true first-contact height) by the Hertz law, the `slide` task's log mu and
// k_d by the friction law; it prints the estimates with 95 % intervals and R^2, a block to
// paste into config/contact.hpp (config::contact), and with --json a summary.
//
//   sysid --probe PROBE.csv [--slide SLIDE.csv] [--json PATH] [--plot-data DIR]
//
// --plot-data writes the samples each fit used beside its model's prediction (the paper's
// Fig. 6 is drawn from them by tools/scripts/plot_sysid.py; this tool stays free of python):
//   DIR/indentation.csv  depth_m (the tip's travel below the fitted first-contact height,
//                        depth + offset), force_n (measured), depth_fit_m (the fitted law's
//                        depth at the measured force, + offset: the fit minimises depth, not
//                        force, residuals)
//   DIR/sliding.csv      normal_force_n, speed_m_s, friction_n (measured), friction_fit_n (the
//                        fitted law), weight (the final Huber weight, < 1: down-weighted)
// (a fit not asked for removes its file from DIR, so that no stale one is drawn).
//
// The tip radius and the Poisson ratio are not identified: config::robot's tip and
// config::contact::kPoisson (the paper's assumption too). Without --probe the friction fit
// uses config::contact::kYoungModulus for the contact size.

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "config/contact.hpp"
#include "config/robot.hpp"
#include "firmware/setup/command_line.hpp"
#include "firmware/setup/json.hpp"
#include "tools/sysid/fit.hpp"
#include "tools/sysid/log_samples.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitError = 1;
constexpr int kExitUsage = firmware::setup::kExitUsage;

const char* kUsage =
    "usage: sysid --probe PROBE.csv [--slide SLIDE.csv] [--json PATH] [--plot-data DIR]\n"
    "  PROBE.csv, SLIDE.csv: firmware --log files of the probe and slide tasks\n"
    "  --plot-data DIR: DIR/indentation.csv and DIR/sliding.csv, the samples and the fits;\n"
    "    draw them with tools/scripts/plot_sysid.py --data DIR [--json PATH] --out FIG.png\n";

void printEstimate(const char* name, const sysid::Estimate& e, double scale, const char* unit) {
  std::printf("  %-4s = %.6g +- %.3g %s (95 %%)\n", name, e.value * scale, e.half_width * scale,
              unit);
}

/// DIR/indentation.csv: the samples fitHertz used, on the fitted surface height.
bool writeIndentation(const std::string& path, std::span<const sysid::IndentationSample> samples,
                      const sysid::HertzFit& fit, double R, double nu) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  std::fprintf(f, "depth_m,force_n,depth_fit_m\n");
  const double offset = fit.offset.value;
  for (const sysid::IndentationSample& s : samples) {
    if (!sysid::inContact(s)) continue;
    std::fprintf(f, "%.9g,%.9g,%.9g\n", s.depth + offset, s.force,
                 sysid::hertzDepth(fit, s.force, R, nu) + offset);
  }
  return std::fclose(f) == 0;
}

/// DIR/sliding.csv: the samples fitFriction used, its prediction and final weight.
bool writeSliding(const std::string& path, std::span<const sysid::SlidingSample> samples,
                  const sysid::FrictionFit& fit, double R, double nu, double E) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  std::fprintf(f, "normal_force_n,speed_m_s,friction_n,friction_fit_n,weight\n");
  for (const sysid::SlidingSample& s : samples) {
    if (!sysid::inSlidingContact(s)) continue;
    std::fprintf(f, "%.9g,%.9g,%.9g,%.9g,%.17g\n", s.normal_force, s.speed, s.friction,
                 sysid::frictionForce(fit, s, R, nu, E), sysid::huberWeight(fit, s, R, nu, E));
  }
  return std::fclose(f) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string probe_path, slide_path, json_path, plot_dir;
  firmware::setup::CommandLine cl;
  auto path = [&cl](const char* name, std::string& out) {
    cl.option(name, [&out](std::string_view value) {
      out = value;
      return std::string();
    });
  };
  path("--probe", probe_path);
  path("--slide", slide_path);
  path("--json", json_path);
  path("--plot-data", plot_dir);
  const std::string parse_error = cl.parse(firmware::setup::tokens(argc, argv));
  if (const auto status = firmware::setup::finish("sysid", parse_error, cl.help(), kUsage)) {
    return *status;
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
  std::vector<sysid::IndentationSample> indentation;
  double E = config::contact::kYoungModulus;
  if (!probe_path.empty()) {
    sysid::LogColumns log;
    if (const std::string error = sysid::readFirmwareLog(probe_path, log); !error.empty()) {
      std::fprintf(stderr, "sysid: %s\n", error.c_str());
      return kExitError;
    }
    indentation = sysid::indentationSamples(log, n);
    hertz = sysid::fitHertz(indentation, R, nu);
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
  std::vector<sysid::SlidingSample> sliding;
  if (!slide_path.empty()) {
    sysid::LogColumns log;
    if (const std::string error = sysid::readFirmwareLog(slide_path, log); !error.empty()) {
      std::fprintf(stderr, "sysid: %s\n", error.c_str());
      return kExitError;
    }
    sliding = sysid::slidingSamples(log, n);
    friction = sysid::fitFriction(sliding, R, nu, E);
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

  std::printf("\n// config/contact.hpp, namespace config::contact (identified by tools/sysid)\n");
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
    using firmware::setup::rounded;
    using firmware::setup::significant;
    firmware::setup::Json j = firmware::setup::Json::object();
    if (!probe_path.empty()) {
      j["hertz"] = {{"young_modulus_pa", significant(hertz.young_modulus.value, 9)},
                    {"young_modulus_ci95", significant(hertz.young_modulus.half_width, 6)},
                    {"offset_m", significant(hertz.offset.value, 9)},
                    {"offset_ci95", significant(hertz.offset.half_width, 6)},
                    {"compliance_m_per_n", significant(hertz.compliance.value, 6)},
                    {"compliance_ci95", significant(hertz.compliance.half_width, 6)},
                    {"r_squared", rounded(hertz.r_squared, 6)},
                    {"rms_m", significant(hertz.rms, 6)},
                    {"samples", hertz.samples}};
    }
    if (!slide_path.empty()) {
      j["friction"] = {{"mu", significant(friction.mu.value, 9)},
                       {"mu_ci95", significant(friction.mu.half_width, 6)},
                       {"k_d", significant(friction.k_d.value, 9)},
                       {"k_d_ci95", significant(friction.k_d.half_width, 6)},
                       {"r_squared", rounded(friction.r_squared, 6)},
                       {"rms_n", significant(friction.rms, 6)},
                       {"samples", friction.samples},
                       {"downweighted", friction.downweighted}};
    }
    if (!firmware::setup::writeJsonFile(j, json_path)) {
      std::fprintf(stderr, "sysid: cannot write %s\n", json_path.c_str());
      return kExitError;
    }
  }

  if (!plot_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(plot_dir, ec);
    const std::filesystem::path dir(plot_dir);
    const std::string indentation_csv = (dir / "indentation.csv").string();
    const std::string sliding_csv = (dir / "sliding.csv").string();
    // A fit not run removes its file: a stale one from an earlier run would be drawn as this.
    if (!ec && probe_path.empty()) std::filesystem::remove(indentation_csv, ec);
    if (!ec && slide_path.empty()) std::filesystem::remove(sliding_csv, ec);
    if (ec ||
        (!probe_path.empty() && !writeIndentation(indentation_csv, indentation, hertz, R, nu)) ||
        (!slide_path.empty() && !writeSliding(sliding_csv, sliding, friction, R, nu, E))) {
      std::fprintf(stderr, "sysid: cannot write the plot data to %s\n", plot_dir.c_str());
      return kExitError;
    }
  }
  return kExitOk;
}
