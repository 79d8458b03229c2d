// sedpack: the command line. Parsing and validation happen here and in the config layer; the
// engine receives only resolved parameter structs.
//
// Exit codes (kExitCodes below; README and docs/RELIABILITY.md): 0 success, 1 I/O or system
// error (with the system's reason), 2 bad input (config, CSV, checkpoint, command line, a folder
// in use), 3 the simulation failed (non-finite state, runaway overlap, a grain leaving the
// domain, fluid solver failure), 128 + n stopped by signal n (SIGINT 130, SIGHUP 129, SIGTERM
// 143) after writing a checkpoint.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sedpack/analysis/packing.hpp"
#include "sedpack/analysis/structure.hpp"
#include "sedpack/config/config.hpp"
#include "sedpack/engine/engine.hpp"
#include "sedpack/engine/run.hpp"
#include "sedpack/io/atomic_file.hpp"
#include "sedpack/io/build_info.hpp"
#include "sedpack/io/contacts_csv.hpp"
#include "sedpack/io/input_error.hpp"
#include "sedpack/io/lammps_data.hpp"
#include "sedpack/io/particles_csv.hpp"
#include "sedpack/io/process.hpp"
#include "sedpack/io/scripts.hpp"
#include "sedpack/render/render.hpp"
#include "sedpack/setup/initial_state.hpp"
#include "sedpack/sweep/sweep.hpp"

namespace fs = std::filesystem;
using namespace sedpack;

namespace {

// The one piece of process-wide state: set by the signal handler, polled by the run loop and
// the sweep. g_signal holds the signal that asked to stop (0: none).
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};

constexpr const char* kExitCodes =
    "Exit codes: 0 ok; 1 I/O or system error (the reason is printed); 2 bad input (config, CSV,\n"
    "checkpoint, command line, output folder in use); 3 the simulation failed (non-finite state,\n"
    "runaway overlap, a grain left the domain, fluid solver failure; the last checkpoint is "
    "kept);\n"
    "128+n stopped by signal n after writing a checkpoint (SIGHUP 129, SIGINT 130, SIGTERM 143).\n"
    "SIGINT, SIGTERM and SIGHUP all stop a run at the end of its step with a checkpoint; a second\n"
    "one ends the program at once (the checkpoint on disk stays valid).";

// The first SIGINT, SIGTERM or SIGHUP asks the run to stop at the end of its step and write a
// checkpoint (SIGTERM is what Slurm and other schedulers send before their kill); the handler
// then restores the default action, so a second one ends the program at once (the checkpoint on
// disk stays valid: it is only ever replaced by an atomic rename).
// A run started by a sweep keeps its handler instead: a scheduler may signal the whole job
// while the sweep forwards the same signal, and that second delivery must not end the case
// before its checkpoint (the sweep itself ends its cases if they do not stop).
std::atomic<bool> g_keep_handler{false};

extern "C" void on_stop_signal(int sig) {
  int none = 0;
  g_signal.compare_exchange_strong(none, sig);
  g_stop.store(true);
  if (!g_keep_handler.load()) std::signal(sig, SIG_DFL);
}

void install_stop_handlers() {
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    sigaction(sig, &sa, nullptr);
  }
}

/// A `sedpack run` started by `sedpack sweep` (which sets SEDPACK_PARENT_PID to its own pid)
/// stops with a checkpoint when the sweep dies, however it dies (SIGKILL included): the kernel
/// sends SIGTERM at the parent's death, and a parent that is already gone is caught by getppid.
void die_with_parent() {
  const char* v = std::getenv(kParentPidVariable);
  if (v == nullptr || *v == '\0') return;
  char* end = nullptr;
  const long pid = std::strtol(v, &end, 10);
  if (end == v || *end != '\0' || pid <= 1) return;
  g_keep_handler.store(true);
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (::getppid() != static_cast<pid_t>(pid)) {
    int none = 0;
    g_signal.compare_exchange_strong(none, SIGTERM);
    g_stop.store(true);
  }
}

/// The config for a saved state: --config if given, else config.toml beside the CSV, else the
/// defaults when --set gives domain.width. Without any of these the state is refused: the box
/// width sets the periodic images and every solid fraction, and a default box for another
/// run's grains gives wrong numbers that look right.
Config config_for_state(const fs::path& csv, const std::string& config_file,
                        const std::vector<std::string>& sets, bool takes_set = true) {
  if (!config_file.empty()) return load_config(config_file, sets);
  const fs::path beside = csv.parent_path() / "config.toml";
  if (fs::exists(beside)) return load_config(beside, sets);
  const bool width_given = std::any_of(sets.begin(), sets.end(), [](const std::string& s) {
    return s.rfind("domain.width=", 0) == 0 || s.rfind("domain.width =", 0) == 0;
  });
  if (!width_given) {
    throw ConfigError(fmt::format(
        "no --config and no config.toml beside {}: the state's box width is needed (give "
        "--config FILE{})",
        csv.string(),
        takes_set ? ", or --set domain.width=W to use the defaults for the rest" : ""));
  }
  std::cerr << "warning: no --config and no config.toml beside " << csv
            << ": using the default config with the --set values\n";
  return parse_config("", "(defaults)", fs::current_path(), sets);
}

/// Unit-slip checks of a saved state against its box (analyze, render): a grain outside the
/// box laterally is refused (the file is not in the box's units); grains that fill only a small
/// part of the box's width get a loud warning.
void check_state_fits_box(const Grains& g, const PeriodicXY& box, const fs::path& csv) {
  double lo_x = HUGE_VAL, hi_x = -HUGE_VAL, lo_y = HUGE_VAL, hi_y = -HUGE_VAL;
  for (std::size_t k = 0; k < g.size(); ++k) {
    const Vec3& x = g.x[k];
    const double tol = 1e-9 * box.lx;
    if (x.x() < -tol || x.x() > box.lx + tol || x.y() < -tol || x.y() > box.ly + tol) {
      throw InputError(fmt::format(
          "{}: grain id {} at (x, y) = ({}, {}) m lies outside the periodic box [0, {}) m "
          "(domain.width of the config): is the config the run's own?",
          csv.string(), g.id[k], x.x(), x.y(), box.lx));
    }
    lo_x = std::min(lo_x, x.x() - g.shape[k].b);
    hi_x = std::max(hi_x, x.x() + g.shape[k].b);
    lo_y = std::min(lo_y, x.y() - g.shape[k].b);
    hi_y = std::max(hi_y, x.y() + g.shape[k].b);
  }
  if (g.size() >= 20 && hi_x - lo_x < 0.5 * box.lx && hi_y - lo_y < 0.5 * box.ly) {
    std::cerr << fmt::format(
        "WARNING: the {} grains of {} span only {:.3g} x {:.3g} m of the {:.3g} m box: the "
        "solid fractions will be far too low unless the box really is that wide (check "
        "domain.width)\n",
        g.size(), csv.string(), hi_x - lo_x, hi_y - lo_y, box.lx);
  }
}

int cmd_run(const std::string& config, const std::string& out, bool out_given,
            const std::string& resume, const std::vector<std::string>& sets, bool quiet) {
  RunOptions opt;
  opt.quiet = quiet;
  opt.stop = &g_stop;
  opt.stop_signal = &g_signal;
  RunResult r;
  if (!resume.empty()) {
    // The checkpoint holds the config; a second one would be silently ignored.
    if (!config.empty()) {
      throw ConfigError(fmt::format(
          "sedpack run: give CONFIG.toml or --resume DIR, not both (the run in {} keeps the "
          "config it was started with; change run.* and output.* keys with --set)",
          resume));
    }
    // A run continues in its own folder (its checkpoint, series.csv and frames are there):
    // --out elsewhere would be ignored, so it is refused (docs/RELIABILITY.md, "Checkpoints").
    std::error_code ec;
    if (out_given && !fs::equivalent(fs::path(out), fs::path(resume), ec)) {
      throw ConfigError(fmt::format(
          "sedpack run: --resume {} continues the run in its own folder; --out {} is refused "
          "(to continue elsewhere, copy the folder first: cp -r {} {} && sedpack run --resume {})",
          resume, out, resume, out, out));
    }
    r = resume_simulation(resume, sets, opt);
    opt.out_dir = resume;
  } else {
    if (config.empty()) throw ConfigError("sedpack run: give CONFIG.toml or --resume DIR");
    const Config cfg = load_config(config, sets);
    opt.out_dir = out;
    r = run_simulation(cfg, opt);
  }
  if (r.reason == StopReason::Interrupted) {
    const int sig = g_signal.load();
    return 128 + (sig != 0 ? sig : SIGINT);
  }
  if (!quiet) {
    std::cout << fmt::format("{} after {:.4g} s simulated ({} steps, {:.1f} s wall); outputs in {}",
                             r.settled ? "settled" : "stopped unsettled", r.sim_time, r.steps,
                             r.wall_seconds, opt.out_dir.string())
              << "\n";
    if (r.packing) {
      const auto opt_text = [](const std::optional<double>& v) {
        return v ? fmt::format("{:.4f}", *v) : std::string("- (spheres)");
      };
      std::cout << fmt::format("Phi = {:.4f}, Z = {:.3f}, chi = {}, S2 = {} (summary.json)",
                               r.packing->packing_fraction, r.packing->contact_number,
                               opt_text(r.packing->chi), opt_text(r.packing->s2))
                << "\n";
    }
  }
  return 0;
}

int cmd_analyze(const std::string& csv, const std::string& config, std::string out,
                const std::vector<std::string>& sets, bool quiet) {
  const Config cfg = config_for_state(csv, config, sets);
  if (out.empty()) out = (fs::path(csv).parent_path() / "analysis").string();
  // Read before creating anything: a malformed CSV leaves no output folder behind.
  const Grains g = read_particles_csv(csv, cfg.particles.density);
  const PeriodicXY box{cfg.domain.width, cfg.domain.width};
  check_state_fits_box(g, box, csv);
  fs::create_directories(out);
  const ContactList contacts = find_contacts(g, box, cfg.contact.normal_stiffness);
  const AnalysisResult a = analyze_packing(g, contacts, box, cfg.analysis);
  nlohmann::json j = analysis_to_json(a);
  j["structure"] =
      structure_to_json(analyze_structure(g, contacts, box, a, cfg.analysis.rattler_contacts));
  const std::string empty_slab = empty_slab_warning(a);
  if (!empty_slab.empty()) {
    std::cerr << "WARNING: " << empty_slab << "\n";
    j["warnings"] = nlohmann::json::array({empty_slab});
  }
  j["source"] = csv;
  j["config"] = config_to_json(cfg);
  write_file_atomically(fs::path(out) / "summary.json",
                        [&](std::ostream& os) { os << j.dump(2) << "\n"; });
  write_profile_csv(a, fs::path(out) / "profile.csv");
  write_contacts_csv(g, contacts, fs::path(out) / "contacts.csv");
  if (!quiet) {
    const auto show = [](const std::optional<double>& v) {
      return v ? fmt::format("{:.4f}", *v) : std::string("null");
    };
    std::cout << fmt::format(
        "Phi = {:.4f}  Z = {:.3f} (no rattlers {:.3f})  chi = {}  S2 = {}  slab [{:.4f}, {:.4f}] "
        "m, "
        "{} grains in slab; written to {}\n",
        a.packing_fraction, a.contact_number, a.contact_number_no_rattlers, show(a.chi), show(a.s2),
        a.slab[0], a.slab[1], a.n_in_slab, out);
  }
  return 0;
}

/// `sedpack convert IN OUT`: a grain state from particles.csv to a LAMMPS data file or back
/// (the format of each from its extension: .data, .lmp, .lammps or else CSV).
int cmd_convert(const std::string& in, const std::string& out, const std::string& config,
                bool quiet) {
  Grains g;
  PeriodicXY box;
  if (is_lammps_data_path(in)) {
    LammpsBox lb;
    // particles.csv holds no masses, so the file's own density is kept (0: the first atom's);
    // a --config's particles.density is checked against it.
    const double density = config.empty() ? 0.0 : load_config(config).particles.density;
    g = read_lammps_data(in, density, &lb);
    box = PeriodicXY{lb.xhi - lb.xlo, lb.yhi - lb.ylo};
  } else {
    const Config cfg = config_for_state(in, config, {}, /*takes_set=*/false);
    g = read_particles_csv(in, cfg.particles.density);
    box = PeriodicXY{cfg.domain.width, cfg.domain.width};
    check_state_fits_box(g, box, in);
  }
  if (is_lammps_data_path(out)) {
    write_lammps_data(g, box, out);
  } else {
    write_particles_csv(g, out);
  }
  if (!quiet) {
    std::cout << fmt::format("wrote {} ({} grains, box {} x {} m)", out, g.size(), box.lx, box.ly)
              << "\n";
  }
  return 0;
}

/// The profile and histogram plots (matplotlib, Debian's /usr/bin/python3: the one that has it).
/// The PNG pictures are already written; a missing interpreter or a failing script is a warning.
/// scripts/plot_run.py DIR [--slab LO HI] (slab: the one the pictures mark, when it is not the
/// summary's: render --config with another analysis.slab).
void run_plot_script(const std::string& dir, bool quiet,
                     const std::optional<std::array<double, 2>>& slab = std::nullopt) {
  const char* python = "/usr/bin/python3";
  const auto found = find_script(self_executable(), "plot_run.py");
  if (!found || ::access(python, X_OK) != 0) {
    if (!quiet) {
      std::cerr << "warning: plots skipped ("
                << (!found ? "plot_run.py not found beside the binary nor in its share/sedpack"
                           : "no /usr/bin/python3")
                << ")\n";
    }
    return;
  }
  const fs::path& script = *found;
  std::cout.flush();
  std::vector<std::string> args = {python, script.string(), dir};
  if (slab) {
    args.insert(args.end(),
                {"--slab", fmt::format("{:.17g}", (*slab)[0]), fmt::format("{:.17g}", (*slab)[1])});
  }
  int code = 0;
  try {
    // --quiet: the script's "wrote ..." line goes too; its errors still reach stderr.
    code = wait_for_child(spawn_child(args, ChildStreams{.log = {}, .quiet_stdout = quiet}));
  } catch (const std::runtime_error& e) {
    std::cerr << "warning: plots skipped: " << e.what() << "\n";
    return;
  }
  if (code != 0) {
    std::cerr << "warning: " << script.string() << " failed ("
              << (code > 128 ? std::string("killed by a signal")
                             : fmt::format("exit code {}", code))
              << "): the profile and histogram plots are missing\n";
  }
}

int cmd_render(const std::string& dir, const std::string& config, int width, int height,
               bool quiet) {
  const fs::path csv = fs::path(dir) / "particles.csv";
  const Config cfg = config_for_state(csv, config, {}, /*takes_set=*/false);
  const Grains g = read_particles_csv(csv, cfg.particles.density);
  const PeriodicXY box{cfg.domain.width, cfg.domain.width};
  check_state_fits_box(g, box, csv);
  std::optional<std::array<double, 2>> slab = cfg.analysis.slab;
  const fs::path summary = fs::path(dir) / "summary.json";
  nlohmann::json j;
  if (fs::exists(summary)) {
    std::ifstream is(summary);
    j = nlohmann::json::parse(is, nullptr, false);
    if (j.is_discarded() || !j.is_object()) j = nlohmann::json::object();
  }
  if (!slab && j.contains("slab") && j["slab"].is_array() && j["slab"].size() == 2 &&
      j["slab"][0].is_number() && j["slab"][1].is_number()) {
    slab = std::array<double, 2>{j["slab"][0].get<double>(), j["slab"][1].get<double>()};
  }
  // The caption: the run's parameters, and its figures when the summary's slab is the one
  // drawn (with another slab from --config they would describe a different slab).
  // The grain shape: alpha of a spheroid, the axis ratios x:y:z of a triaxial ellipsoid.
  const std::string shape_text =
      cfg.particles.shape == GrainShape::Ellipsoid
          ? fmt::format("axes {:g}", fmt::join(cfg.particles.axis_ratios, ":"))
          : fmt::format("alpha {:g}", cfg.particles.aspect_ratio);
  std::string caption = fmt::format("{}  mu {:g}  eta {:g} pa s", shape_text, cfg.contact.friction,
                                    cfg.fluid.viscosity);
  const auto figure = [&](const char* key, const char* name, const char* spec) {
    if (j.contains(key) && j[key].is_number()) {
      caption += fmt::format(fmt::runtime(std::string("  {} ") + spec), name, j[key].get<double>());
    }
  };
  if (!cfg.analysis.slab) {
    figure("packing_fraction", "phi", "{:.4f}");
    figure("contact_number", "contacts/grain", "{:.2f}");
    figure("chi", "chi", "{:.3f}");
  }
  const auto files = render_run_pictures(g, box, slab, dir, width, height, caption);
  if (!quiet) {
    for (const auto& f : files) std::cout << "wrote " << f.string() << "\n";
  }
  // The plots mark the same slab as the pictures (the config's, when it sets one).
  run_plot_script(dir, quiet, cfg.analysis.slab);
  return 0;
}

}  // namespace

// Every error of a command is caught and turned into an exit code below; what could still escape
// (std::bad_alloc while building the command line) should terminate.
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  CLI::App app{
      "sedpack: sedimentation of spheroids (prolate or oblate) through a viscous fluid into loose "
      "packings,\n"
      "and their analysis (packing fraction, contact number, orientational order)."};
  app.require_subcommand(1);
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "No progress or summary lines");
  app.set_version_flag("--version", build_line(build_info()),
                       "Print the version, the source commit and the compiler of this build");

  std::string config, out = "out", resume, csv, analyze_out, render_config;
  std::vector<std::string> sets;
  auto* run = app.add_subcommand("run", "Run one simulation (see docs/CONFIG.md for the keys)");
  run->add_option("config", config, "Config file (TOML)");
  run->add_option("-o,--out", out, "Output directory (with --resume: only DIR itself)")
      ->capture_default_str();
  run->add_option("--resume", resume, "Continue the run in DIR from its checkpoint");
  run->add_option("--set", sets, "Override a config key: --set fluid.viscosity=0.5 (repeatable)");
  run->add_flag("-q,--quiet", quiet, "No progress line");
  run->footer(
      "Config keys and their defaults (`sedpack keys` for the meaning and range of each; "
      "docs/CONFIG.md):\n" +
      config_keys_brief());

  std::vector<std::string> keys_only;
  bool keys_markdown = false;
  auto* keys = app.add_subcommand(
      "keys", "List the config keys: default, unit, allowed values and meaning (docs/CONFIG.md)");
  keys->add_option("key", keys_only, "Only these keys (dotted: fluid.viscosity)");
  keys->add_flag("--markdown", keys_markdown,
                 "The Markdown table of docs/CONFIG.md, \"Keys\", instead");

  auto* analyze = app.add_subcommand("analyze", "Analyse a saved state (a particles.csv)");
  analyze->add_option("particles", csv, "particles.csv to analyse")->required();
  analyze->add_option("--config", config,
                      "Config of the state (default: config.toml beside the CSV)");
  analyze->add_option("-o,--out", analyze_out, "Output directory (default: DIR/analysis)");
  analyze->add_option("--set", sets, "Override a config key (repeatable)");
  analyze->add_flag("-q,--quiet", quiet, "No summary line");

  std::string convert_in, convert_out, convert_config;
  auto* convert = app.add_subcommand(
      "convert", "Convert a grain state: particles.csv <-> LAMMPS data file (docs/FORMATS.md)");
  convert->add_option("input", convert_in, "particles.csv, or a LAMMPS data file (.data)")
      ->required();
  convert
      ->add_option("output", convert_out,
                   "Output: .data, .lmp or .lammps for LAMMPS (atom_style ellipsoid), else CSV")
      ->required();
  convert->add_option("--config", convert_config,
                      "Config of the state (default: config.toml beside a CSV input)");
  convert->add_flag("-q,--quiet", quiet, "No summary line");

  std::string render_dir;
  int width = 1200, height = 900;
  auto* render = app.add_subcommand("render", "Write PNG pictures of a run's final packing");
  render->add_option("dir", render_dir, "Run directory (holds particles.csv)")->required();
  render->add_option("--config", render_config, "Config (default: DIR/config.toml)");
  render->add_option("--width", width, "Image width in pixels (16 to 16384)")
      ->capture_default_str()
      ->check(CLI::Range(16, 16384));
  render->add_option("--height", height, "Image height in pixels (16 to 16384)")
      ->capture_default_str()
      ->check(CLI::Range(16, 16384));
  render->add_flag("-q,--quiet", quiet, "No file list");

  SweepOptions sweep_opt;
  std::string sweep_file, sweep_out, shard;
  auto* sweep = app.add_subcommand(
      "sweep",
      "Run a grid of cases over alpha, mu, eta, seeds..., then the tables and figures "
      "(docs/SWEEP.md)");
  sweep->add_option("sweep_file", sweep_file, "Sweep file (TOML)")->required();
  sweep->add_option("-o,--out", sweep_out, "Output folder (default: the sweep file's `out`)");
  sweep->add_option("-j,--jobs", sweep_opt.jobs, "Cases run at once (0 = number of cores)")
      ->capture_default_str();
  sweep->add_option("--shard", shard, "i/n: run only the cases with index % n == i");
  sweep->add_flag("--collect", sweep_opt.collect,
                  "No runs: merge every case's summary.json into the tables and figures");
  sweep
      ->add_option("--summaries", sweep_opt.summaries,
                   "A folder of finished case folders (e.g. summaries kept in git): cases it "
                   "holds are not run and go into the tables; repeatable, the first wins")
      ->allow_extra_args(false);
  sweep->add_flag("-q,--quiet", quiet, "No progress lines");

  app.footer(kExitCodes);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);  // 0
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints what is wrong; a command-line mistake is bad input like any other: exit 2.
    app.exit(e);
    return 2;
  }
  install_stop_handlers();
  try {
    if (*run) {
      die_with_parent();
      return cmd_run(config, out, run->get_option("--out")->count() > 0, resume, sets, quiet);
    }
    if (*keys) {
      std::cout << (keys_markdown ? config_keys_markdown() : config_keys_text(keys_only));
      return 0;
    }
    if (*analyze) return cmd_analyze(csv, config, analyze_out, sets, quiet);
    if (*sweep) {
      sweep_opt.sweep_file = sweep_file;
      if (!sweep_out.empty()) sweep_opt.out = sweep_out;
      if (!shard.empty())
        std::tie(sweep_opt.shard_index, sweep_opt.shard_count) = parse_shard(shard);
      sweep_opt.quiet = quiet;
      sweep_opt.stop = &g_stop;  // sedpack_binary left empty: the sweep uses /proc/self/exe
      sweep_opt.stop_signal = &g_signal;
      return run_sweep(sweep_opt);
    }
    if (*render) return cmd_render(render_dir, render_config, width, height, quiet);
    if (*convert) return cmd_convert(convert_in, convert_out, convert_config, quiet);
  } catch (const ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const SetupError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const SimulationError& e) {
    // The message names the grain, the step and what checkpoint is left (engine/run.cpp).
    std::cerr << "simulation failed: " << e.what() << "\n";
    return 3;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory (the machine could not give sedpack the memory it "
                 "asked for; see docs/CONFIG.md, \"Plausibility checks\", for the estimate)\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
