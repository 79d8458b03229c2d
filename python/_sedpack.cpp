// _sedpack: the compiled half of the Python module (python/sedpack/__init__.py is the other;
// docs/PYTHON.md). It exposes the engine's own entry points, nothing re-implemented: the config
// parser with its validation and messages, run_simulation / resume_simulation (the GIL released
// while the engine runs) and the analysis `sedpack analyze` performs. (A sweep runs the sedpack
// binary, as from the shell: sedpack.sweep in __init__.py.) Values cross
// as TOML text (configs), JSON text (summaries) and CSV text (grain states), the forms the CLI
// reads and writes, so a result from Python is bit for bit the CLI's.
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sedpack/analysis/packing.hpp"
#include "sedpack/analysis/structure.hpp"
#include "sedpack/config/config.hpp"
#include "sedpack/engine/engine.hpp"
#include "sedpack/engine/run.hpp"
#include "sedpack/fluid/stokes.hpp"
#include "sedpack/io/build_info.hpp"
#include "sedpack/io/input_error.hpp"
#include "sedpack/io/particles_csv.hpp"
#include "sedpack/setup/initial_state.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace sedpack;

namespace {

/// A JSON value as the Python object json.loads makes of it (exact: doubles travel in
/// nlohmann's shortest round-trip text).
py::object from_json(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

/// The canonical TOML of a config text and its resolved values as a dict.
py::tuple parse(const std::string& text, const std::string& source, const std::string& base_dir,
                const std::vector<std::string>& sets) {
  const Config c =
      parse_config(text, source, base_dir.empty() ? fs::current_path() : fs::path(base_dir), sets);
  return py::make_tuple(config_to_toml(c), from_json(config_to_json(c)));
}

py::tuple load_file(const std::string& path, const std::vector<std::string>& sets) {
  const Config c = load_config(path, sets);
  return py::make_tuple(config_to_toml(c), from_json(config_to_json(c)));
}

/// What a progress callback receives, and how a Python exception raised in it (or a Ctrl-C)
/// stops the run: the flag makes the run write its checkpoint and return, and the exception is
/// raised again once it has.
struct PythonHooks {
  py::object progress;  // None or callable(dict)
  py::object log;       // None or callable(str)
  std::atomic<bool> stop{false};
  std::optional<py::error_already_set> error;

  void attach(RunOptions& opt) {
    opt.stop = &stop;
    opt.log = [this](const std::string& line) {
      const py::gil_scoped_acquire gil;
      if (log.is_none()) {
        py::print(line, py::arg("file") = py::module_::import("sys").attr("stderr"));
      } else {
        call(log, py::str(line));
      }
    };
    opt.on_row = [this](const RunProgress& p) {
      const py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) {  // Ctrl-C: KeyboardInterrupt after the checkpoint
        error.emplace();
        stop = true;
        return;
      }
      if (progress.is_none()) return;
      py::dict d;
      d["time"] = p.time;
      d["steps"] = p.steps;
      d["settled"] = p.settled;
      d["mobile"] = p.mobile;
      d["kinetic_energy"] = p.kinetic_energy;
      d["max_speed"] = p.max_speed;
      d["contacts"] = p.contacts;
      d["stage"] = std::string(p.stage);
      d["wall_seconds"] = p.wall_seconds;
      call(progress, d);
    };
  }

  template <class... A>
  void call(const py::object& f, A&&... args) {
    if (error) return;
    try {
      f(std::forward<A>(args)...);
    } catch (py::error_already_set& e) {
      error.emplace(std::move(e));
      stop = true;
    }
  }

  void rethrow() {
    if (error) {
      py::error_already_set e = std::move(*error);
      error.reset();
      throw e;
    }
  }
};

py::dict result_dict(const RunResult& r) {
  py::dict d;
  static const char* const kReasons[] = {"settled", "max_time", "max_steps", "interrupted"};
  d["stop_reason"] = kReasons[static_cast<int>(r.reason)];
  d["settled"] = r.settled;
  d["sim_time"] = r.sim_time;
  d["steps"] = r.steps;
  d["time_step"] = r.time_step;
  d["wall_seconds"] = r.wall_seconds;
  d["n_grains"] = r.n_grains;
  return d;
}

/// Runs `body(options)` (run_simulation or resume_simulation) into `dir` with the GIL released
/// and the Python hooks attached; a Python exception from a hook is raised once the run is back.
template <class Body>
py::dict with_hooks(const std::string& dir, bool quiet, const py::object& progress,
                    const py::object& log, Body&& body) {
  PythonHooks hooks;
  hooks.progress = progress;
  hooks.log = log;
  RunOptions opt;
  opt.out_dir = dir;
  opt.quiet = quiet;
  hooks.attach(opt);
  RunResult r;
  {
    const py::gil_scoped_release nogil;
    r = body(opt);
  }
  hooks.rethrow();
  return result_dict(r);
}

py::dict run(const std::string& toml, const std::string& out, bool quiet,
             const py::object& progress, const py::object& log) {
  const Config cfg = parse_config(toml, "config", fs::current_path());
  return with_hooks(out, quiet, progress, log,
                    [&](const RunOptions& opt) { return run_simulation(cfg, opt); });
}

py::dict resume(const std::string& dir, const std::vector<std::string>& sets, bool quiet,
                const py::object& progress, const py::object& log) {
  return with_hooks(dir, quiet, progress, log,
                    [&](const RunOptions& opt) { return resume_simulation(dir, sets, opt); });
}

/// `sedpack analyze` on a grain state given as particles.csv text (`name` stands for it in
/// messages): the geometric contact network and the packing analysis, as summary.json has them.
py::object analyze(const std::string& csv_text, const std::string& name, const std::string& toml) {
  const Config cfg = parse_config(toml, "config", fs::current_path());
  nlohmann::json j;
  {
    const py::gil_scoped_release nogil;
    const Grains g = parse_particles_csv(csv_text, name, cfg.particles.density);
    const PeriodicXY box{cfg.domain.width, cfg.domain.width};
    const ContactList contacts = find_contacts(g, box, cfg.contact.normal_stiffness);
    const AnalysisResult a = analyze_packing(g, contacts, box, cfg.analysis);
    j = analysis_to_json(a);
    j["structure"] =
        structure_to_json(analyze_structure(g, contacts, box, a, cfg.analysis.rattler_contacts));
  }
  return from_json(j);
}

}  // namespace

PYBIND11_MODULE(_sedpack, m) {
  m.doc() = "sedpack's engine, config parser and analysis (use the package `sedpack`)";
  m.attr("__version__") = SEDPACK_VERSION;
  m.attr("build") = from_json(build_info_json(build_info()));
  m.attr("build_binary") = SEDPACK_BUILD_BINARY;
  m.attr("install_binary") = SEDPACK_INSTALL_BINARY;

  // The CLI's error classes, with its messages; ValueError for bad input, RuntimeError for a
  // failed simulation.
  static py::exception<ConfigError> config_error(m, "ConfigError", PyExc_ValueError);
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<SetupError> setup_error(m, "SetupError", PyExc_ValueError);
  static py::exception<SimulationError> simulation_error(m, "SimulationError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ConfigError& e) {
      config_error(e.what());
    } catch (const InputError& e) {
      input_error(e.what());
    } catch (const SetupError& e) {
      setup_error(e.what());
    } catch (const SimulationError& e) {
      simulation_error(e.what());
    } catch (const FluidSolveError& e) {
      simulation_error(e.what());
    } catch (const fs::filesystem_error& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });

  m.def("parse", &parse, py::arg("text"), py::arg("source"), py::arg("base_dir"), py::arg("sets"));
  m.def("load_file", &load_file, py::arg("path"), py::arg("sets"));
  m.def("config_keys", &config_keys);
  m.def("config_key_docs", [] {
    py::list out;
    for (const auto& d : config_key_docs()) {
      py::dict row;
      row["key"] = d.key;
      row["meaning"] = d.meaning;
      row["unit"] = d.unit;
      row["default"] = d.default_value;
      row["allowed"] = d.allowed;
      row["source"] = d.source;
      out.append(row);
    }
    return out;
  });
  m.def("run", &run, py::arg("toml"), py::arg("out"), py::arg("quiet"), py::arg("progress"),
        py::arg("log"));
  m.def("resume", &resume, py::arg("dir"), py::arg("sets"), py::arg("quiet"), py::arg("progress"),
        py::arg("log"));
  m.def("analyze", &analyze, py::arg("csv_text"), py::arg("name"), py::arg("toml"));
}
