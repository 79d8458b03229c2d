// Helpers for the whole-program tests: run the built `sedpack` binary (SEDPACK_BINARY) as a child
// process with its output captured, in a temporary folder that is removed afterwards, and write
// the small configs and initial states the tests run from.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace sedpack::regression {

namespace fs = std::filesystem;

inline const fs::path kBinary = SEDPACK_BINARY;

/// Sanitized builds (ASan + UBSan, scripts/test.sh) run several times slower: the time limits
/// of the process tests are multiplied by this.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr int kTimeScale = 5;
#else
inline constexpr int kTimeScale = 1;
#endif
inline const fs::path kSourceDir = SEDPACK_SOURCE_DIR;

/// A fresh folder under the system temp directory, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "sedpack-regression-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }
  [[nodiscard]] fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::ostringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

inline void write_text(const fs::path& p, const std::string& text) {
  std::ofstream os(p, std::ios::binary);
  os << text;
  if (!os) throw std::runtime_error("cannot write " + p.string());
}

inline nlohmann::json read_json(const fs::path& p) {
  return nlohmann::json::parse(slurp(p));
}

inline std::string first_line(const fs::path& p) {
  std::ifstream is(p);
  std::string line;
  std::getline(is, line);
  return line;
}

/// Exit code of a waited-for child: its status, or 128 + signal as a shell reports it.
inline int exit_code(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

/// A running `sedpack` with stdin from /dev/null and stdout, stderr into files (or, with a
/// terminal, both into a pseudo-terminal, so that the program sees isatty(2)).
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& out_file, const fs::path& err_file,
        bool pty = false) {
    std::vector<std::string> argv_s{kBinary.string()};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::string slave_name;
    if (pty) {
      master_ = ::posix_openpt(O_RDWR | O_NOCTTY);
      if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0) {
        throw std::runtime_error("cannot open a pseudo-terminal");
      }
      slave_name = ::ptsname(master_);
    }
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int in = ::open("/dev/null", O_RDONLY);
      ::dup2(in, 0);
      if (pty) {
        ::setsid();
        const int s = ::open(slave_name.c_str(), O_RDWR);
        ::dup2(s, 1);
        ::dup2(s, 2);
      } else {
        const int o = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int e = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(o, 1);
        ::dup2(e, 2);
      }
      // Idle OpenMP threads sleep instead of spinning: on a loaded 2-core machine spinning
      // threads of one child starve the others (results do not depend on it).
      ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !done_) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
    if (master_ >= 0) ::close(master_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  void signal(int sig) const { ::kill(pid_, sig); }

  /// Reads what the pseudo-terminal holds so far (non-blocking); empty without one.
  std::string drain_pty() {
    if (master_ < 0) return {};
    char buf[4096];
    for (;;) {
      pollfd p{master_, POLLIN, 0};
      if (::poll(&p, 1, 0) <= 0 || !(p.revents & POLLIN)) break;
      const ssize_t n = ::read(master_, buf, sizeof buf);
      if (n <= 0) break;
      pty_text_.append(buf, static_cast<std::size_t>(n));
    }
    return pty_text_;
  }

  /// Waits up to `limit` for the exit; -1 (and the child killed) if it did not exit in time.
  int wait(std::chrono::duration<double> limit = std::chrono::seconds(120)) {
    const auto until = std::chrono::steady_clock::now() + limit * kTimeScale;
    for (;;) {
      drain_pty();  // keep the terminal from filling up
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        done_ = true;
        drain_pty();
        return exit_code(st);
      }
      if (std::chrono::steady_clock::now() > until) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &st, 0);
        done_ = true;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

 private:
  pid_t pid_ = -1;
  int master_ = -1;
  bool done_ = false;
  std::string pty_text_;
};

struct Outcome {
  int code = -1;
  std::string out, err;
};

/// Runs `sedpack ARGS...` to completion; its output is captured in files inside `tmp`.
inline Outcome sedpack(const TempDir& tmp, const std::vector<std::string>& args) {
  static int counter = 0;
  const auto tag = std::to_string(counter++);
  const fs::path out = tmp / ("stdout" + tag), err = tmp / ("stderr" + tag);
  Outcome r;
  {
    Child c(args, out, err);
    r.code = c.wait();
  }
  r.out = slurp(out);
  r.err = slurp(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

/// A small sedimentation: 30 grains (the default alpha = 0.6, r_v = 2 mm) on a random base layer in
/// a 15 mm box, one thread, 2000 steps. `extra` is appended (later sections may repeat none of
/// these keys: TOML forbids redefining them, so use --set to change one).
inline std::string tiny_config(const std::string& extra = "") {
  return "[domain]\nwidth = 0.015\nheight = 0.03\n"
         "[particles]\ncount = 30\nequivalent_radius = 0.002\naspect_ratio = 0.6\n" +
         extra;
}

/// The standard [run] section for tiny_config: one thread, `steps` steps.
inline std::string run_section(long steps, int threads = 1) {
  return "[run]\nseed = 3\nthreads = " + std::to_string(threads) +
         "\nmax_steps = " + std::to_string(steps) + "\nmax_time = 100.0\n";
}

/// particles.csv of a slightly compressed nx x nx x nz lattice of alpha = 0.6, r_v = 2 mm
/// spheroids standing upright on the floor: neighbours 2a - d apart sideways and 2b - d apart
/// vertically (periodically across the box sides too), the bottom layer d into the floor, with
/// d = 1e-6 m (0.07 % of a). Every grain starts in contact with its six neighbours (or the
/// floor), so from the first step on there is a dense, persistent network with tangential spring
/// history. Small random tilts (up to ~0.01 rad: they change the extents by ~1e-7 m, less than
/// d) and velocities (up to 1 cm/s, spins up to 5 rad/s) break the lattice symmetry so that the
/// grains do not all move alike. Returns the box width nx (2a - d).
///
/// With `c_over_a` other than 1 the grains are triaxial (column c = c_over_a a, the body-y
/// semi-axis, written), ny rows of them 2c - d apart along y; the box stays nx (2a - d) wide, so
/// choose ny (2c - d) within a few d of it.
inline double lattice_csv(const fs::path& path, int nx, int nz, unsigned seed, int ny = 0,
                          double c_over_a = 1.0) {
  const double rv = 0.002, alpha = 0.6, d = 1e-6;
  const double b = rv / std::cbrt(alpha), a = alpha * b;  // a b^2 = r_v^3
  const double c = c_over_a * a;
  const bool triaxial = c_over_a != 1.0;
  if (ny <= 0) ny = nx;
  const double sx = 2.0 * a - d, sy = 2.0 * c - d, sz = 2.0 * b - d;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::ostringstream os;
  os.precision(17);
  os << "id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,a,b," << (triaxial ? "c," : "") << "fixed\n";
  int id = 0;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        // q = (1, ex, ey, 0) / norm: a tilt of about 2 |e| about a horizontal axis
        const double ex = 0.005 * u(rng), ey = 0.005 * u(rng);
        const double inv = 1.0 / std::sqrt(1.0 + ex * ex + ey * ey);
        os << id++ << ',' << (i + 0.5) * sx << ',' << (j + 0.5) * sy << ',' << b - d + k * sz << ','
           << inv << ',' << ex * inv << ',' << ey * inv << ",0";
        for (int m = 0; m < 3; ++m) os << ',' << 0.01 * u(rng);
        for (int m = 0; m < 3; ++m) os << ',' << 5.0 * u(rng);
        os << ',' << a << ',' << b << ',';
        if (triaxial) os << c << ',';
        os << "0\n";
      }
    }
  }
  write_text(path, os.str());
  return nx * sx;
}

/// A config that starts from `csv` on the bare floor in a box of `width`, with a fixed time step
/// of 2 us (t_c / 27 for these grains; "auto" would give t_c / 20).
inline std::string lattice_config(const fs::path& csv, double width, long steps, int threads = 1) {
  std::ostringstream os;
  os.precision(17);
  os << "[domain]\nwidth = " << width << "\nheight = 0.05\nbase = \"floor\"\n"
     << "[particles]\ninitial = \"" << csv.string() << "\"\n"
     << run_section(steps, threads) << "time_step = 2e-6\n[output]\nseries_interval = 2e-5\n";
  return os.str();
}

/// Lines of a text file.
inline std::vector<std::string> lines_of(const fs::path& p) {
  std::vector<std::string> v;
  std::ifstream is(p);
  for (std::string line; std::getline(is, line);) v.push_back(line);
  return v;
}

}  // namespace sedpack::regression
