#include "sedpack/io/vtk.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <regex>
#include <variant>

#include "sedpack/io/atomic_file.hpp"
#include "sedpack/io/csv_text.hpp"
#include "sedpack/io/input_error.hpp"

namespace sedpack {

namespace {

using ArrayData = std::variant<std::vector<double>, std::vector<float>, std::vector<std::int64_t>,
                               std::vector<std::uint8_t>>;

struct Array {
  std::string name;
  int components = 1;
  ArrayData data;
  std::vector<std::string> component_names;  ///< optional, written as ComponentNameK
};

const char* vtk_type(const ArrayData& d) {
  switch (d.index()) {
    case 0:
      return "Float64";
    case 1:
      return "Float32";
    case 2:
      return "Int64";
    default:
      return "UInt8";
  }
}

std::size_t byte_size(const ArrayData& d) {
  return std::visit([](const auto& v) { return v.size() * sizeof(v[0]); }, d);
}

// ASCII values, `per_line` numbers to a line. Floats use the shortest text that reads back
// exactly ("{}" of a float is float-shortest, so Float32 arrays stay short).
void append_ascii(std::string& out, const ArrayData& d, int per_line) {
  std::visit(
      [&](const auto& v) {
        for (std::size_t k = 0; k < v.size(); ++k) {
          if constexpr (std::is_same_v<std::decay_t<decltype(v[0])>, std::uint8_t>) {
            fmt::format_to(std::back_inserter(out), "{}", static_cast<int>(v[k]));
          } else {
            fmt::format_to(std::back_inserter(out), "{}", v[k]);
          }
          out += ((k + 1) % static_cast<std::size_t>(per_line) == 0) ? '\n' : ' ';
        }
      },
      d);
  if (out.empty() || out.back() != '\n') out += '\n';
}

// Opening of a DataArray element (without the closing '>' or '/>').
std::string array_open(const Array& a, VtuEncoding enc, std::uint64_t offset) {
  std::string s = fmt::format(R"(<DataArray type="{}" Name="{}" NumberOfComponents="{}")",
                              vtk_type(a.data), a.name, a.components);
  for (std::size_t c = 0; c < a.component_names.size(); ++c) {
    s += fmt::format(R"( ComponentName{}="{}")", c, a.component_names[c]);
  }
  if (enc == VtuEncoding::Ascii) {
    s += R"( format="ascii")";
  } else {
    s += fmt::format(R"( format="appended" offset="{}")", offset);
  }
  return s;
}

constexpr const char* kByteOrder =
    std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";

}  // namespace

Mat3 glyph_shape_tensor(const Spheroid& s, const Vec3& u) {
  // R diag(a, a, b) R^T with R's third column = u: a (I - u u^T) + b u u^T.
  return s.a * Mat3::Identity() + (s.b - s.a) * (u * u.transpose());
}

void write_vtu(const Grains& g, const std::filesystem::path& path, VtuEncoding enc, double time) {
  const std::size_t n = g.size();
  const bool with_c = g.has_triaxial();
  std::vector<Array> point_data;
  {
    std::vector<std::int64_t> id(g.id.begin(), g.id.end());
    std::vector<std::uint8_t> fixed(g.fixed.begin(), g.fixed.end());
    std::vector<float> vel(3 * n), angvel(3 * n), ori(4 * n), semi(3 * n), axis(3 * n),
        tensor(9 * n), cos_theta(n);
    const auto f = [](double v) { return static_cast<float>(v); };
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 u = long_axis(g.q[i]);
      // A triaxial grain's glyph tensor: R diag(a, c, b) R^T.
      const Mat3 t = g.is_triaxial(i) ? Mat3(g.q[i].normalized().toRotationMatrix() *
                                             g.ellipsoid(i).semi_axes().asDiagonal() *
                                             g.q[i].normalized().toRotationMatrix().transpose())
                                      : glyph_shape_tensor(g.shape[i], u);
      for (int k = 0; k < 3; ++k) {
        vel[3 * i + k] = f(g.v[i][k]);
        angvel[3 * i + k] = f(g.w[i][k]);
        axis[3 * i + k] = f(u[k]);
        for (int l = 0; l < 3; ++l)
          tensor[9 * i + 3 * static_cast<std::size_t>(k) + l] = f(t(k, l));
      }
      ori[4 * i + 0] = f(g.q[i].w());
      ori[4 * i + 1] = f(g.q[i].x());
      ori[4 * i + 2] = f(g.q[i].y());
      ori[4 * i + 3] = f(g.q[i].z());
      semi[3 * i + 0] = f(g.shape[i].a);
      semi[3 * i + 1] = f(g.semi_axis_y(i));
      semi[3 * i + 2] = f(g.shape[i].b);
      cos_theta[i] = f(std::abs(u.z()));
    }
    point_data.push_back({"id", 1, std::move(id), {}});
    point_data.push_back({"fixed", 1, std::move(fixed), {}});
    point_data.push_back({"velocity", 3, std::move(vel), {}});
    point_data.push_back({"angular_velocity", 3, std::move(angvel), {}});
    point_data.push_back({"orientation", 4, std::move(ori), {"w", "x", "y", "z"}});
    point_data.push_back({"semi_axes", 3, std::move(semi),
                          with_c ? std::vector<std::string>{"a", "c", "b"}
                                 : std::vector<std::string>{"a", "a", "b"}});
    point_data.push_back({"long_axis", 3, std::move(axis), {}});
    point_data.push_back({"shape_tensor", 9, std::move(tensor), {}});
    point_data.push_back({"cos_theta", 1, std::move(cos_theta), {}});
  }
  std::vector<double> pts(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) pts[3 * i + k] = g.x[i][k];
  }
  Array points{"Points", 3, std::move(pts), {}};
  std::vector<std::int64_t> conn(n), offs(n);
  for (std::size_t i = 0; i < n; ++i) {
    conn[i] = static_cast<std::int64_t>(i);
    offs[i] = static_cast<std::int64_t>(i + 1);
  }
  std::vector<Array> cells;
  cells.push_back({"connectivity", 1, std::move(conn), {}});
  cells.push_back({"offsets", 1, std::move(offs), {}});
  cells.push_back({"types", 1, std::vector<std::uint8_t>(n, 1), {}});  // 1 = VTK_VERTEX

  // Order in which arrays appear in the file (and in the appended block).
  std::vector<const Array*> order;
  order.reserve(point_data.size() + 1 + cells.size());
  for (const Array& a : point_data) order.push_back(&a);
  order.push_back(&points);
  for (const Array& a : cells) order.push_back(&a);
  std::vector<std::uint64_t> offsets(order.size(), 0);
  std::uint64_t running = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    offsets[k] = running;
    running += sizeof(std::uint64_t) + byte_size(order[k]->data);
  }

  write_file_atomically(path, [&](std::ostream& os) {
    std::string s;
    s += "<?xml version=\"1.0\"?>\n";
    s += fmt::format(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"{}\" "
        "header_type=\"UInt64\">\n",
        kByteOrder);
    s += "  <UnstructuredGrid>\n";
    if (std::isfinite(time)) {
      s += "    <FieldData>\n";
      s += "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
           "format=\"ascii\">";
      csv::append_double(s, time);
      s += "</DataArray>\n    </FieldData>\n";
    }
    s += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", n, n);
    std::size_t k = 0;
    const auto emit = [&](const Array& a, int per_line, const char* indent) {
      s += indent;
      s += array_open(a, enc, offsets[k++]);
      if (enc == VtuEncoding::Ascii) {
        s += ">\n";
        append_ascii(s, a.data, per_line);
        s += indent;
        s += "</DataArray>\n";
      } else {
        s += "/>\n";
      }
    };
    s += "      <PointData Scalars=\"cos_theta\" Vectors=\"velocity\" "
         "Tensors=\"shape_tensor\">\n";
    for (const Array& a : point_data) emit(a, a.components, "        ");
    s += "      </PointData>\n";
    s += "      <Points>\n";
    emit(points, 3, "        ");
    s += "      </Points>\n";
    s += "      <Cells>\n";
    for (const Array& a : cells) emit(a, 16, "        ");
    s += "      </Cells>\n";
    s += "    </Piece>\n";
    s += "  </UnstructuredGrid>\n";
    os << s;
    if (enc == VtuEncoding::AppendedRaw) {
      // Each block: its byte count (UInt64, header_type) then the raw values.
      os << "  <AppendedData encoding=\"raw\">\n   _";
      for (const Array* a : order) {
        const std::uint64_t nbytes = byte_size(a->data);
        os.write(reinterpret_cast<const char*>(&nbytes), sizeof nbytes);
        std::visit(
            [&](const auto& v) {
              os.write(reinterpret_cast<const char*>(v.data()),
                       static_cast<std::streamsize>(v.size() * sizeof(v[0])));
            },
            a->data);
      }
      os << "\n  </AppendedData>\n";
    }
    os << "</VTKFile>\n";
  });
}

// ---------------------------------------------------------------------------------------------

namespace {

std::string frame_name(std::int64_t index) {
  return fmt::format("frames/frame_{:06d}.vtu", index);
}

// Index from "frames/frame_000123.vtu"; -1 if the name has another form.
std::int64_t frame_index(const std::string& file) {
  static const std::regex re(R"(^frames/frame_(\d+)\.vtu$)");
  std::smatch m;
  if (!std::regex_match(file, m, re)) return -1;
  return std::stoll(m[1].str());
}

}  // namespace

FrameWriter::FrameWriter(std::filesystem::path run_dir, bool resume, double resume_time,
                         VtuEncoding encoding)
    : run_dir_(std::move(run_dir)), encoding_(encoding) {
  std::filesystem::create_directories(run_dir_ / "frames");
  if (!resume || !std::filesystem::exists(pvd_path())) return;

  const std::string file = pvd_path().string();
  const std::string text = csv::read_file_text(file);
  const std::vector<std::string_view> lines = csv::split_lines(text);
  static const std::regex dataset(R"(<DataSet\b([^>]*)/?>)");
  static const std::regex ts(R"(\btimestep\s*=\s*"([^"]*)\")");
  static const std::regex fl(R"(\bfile\s*=\s*"([^"]*)\")");
  for (std::size_t li = 0; li < lines.size(); ++li) {
    const std::string line(lines[li]);
    std::smatch m, mt, mf;
    if (!std::regex_search(line, m, dataset)) continue;
    const std::string attrs = m[1].str();
    if (!std::regex_search(attrs, mt, ts) || !std::regex_search(attrs, mf, fl)) {
      throw InputError(
          fmt::format("{}:{}: column 'timestep': DataSet without timestep or file", file, li + 1));
    }
    const auto t = csv::parse_double(mt[1].str());
    if (!t || !std::isfinite(*t)) {
      throw InputError(
          fmt::format("{}:{}: column 'timestep': '{}' is not a number", file, li + 1, mt[1].str()));
    }
    Entry e{*t, mf[1].str(), frame_index(mf[1].str())};
    if (e.time <= resume_time) {
      entries_.push_back(e);
    } else if (e.index >= 0) {
      std::error_code ec;  // a frame written after the checkpoint: it will be redone
      std::filesystem::remove(run_dir_ / e.file, ec);
    }
  }
  for (const Entry& e : entries_) next_index_ = std::max(next_index_, e.index + 1);
}

void FrameWriter::write(const Grains& g, double time) {
  // The new frame's file first: if it cannot be written (a full disk), the list and frames.pvd
  // stay as they were. The frames it replaces leave the list, then the .pvd is rewritten, and
  // only then are their files removed, so frames.pvd never names a file that is gone.
  Entry e{time, frame_name(next_index_), next_index_};
  write_vtu(g, run_dir_ / e.file, encoding_, time);
  ++next_index_;
  const auto stale = std::stable_partition(entries_.begin(), entries_.end(),
                                           [&](const Entry& x) { return x.time < time; });
  std::vector<Entry> dropped(stale, entries_.end());
  entries_.erase(stale, entries_.end());
  entries_.push_back(std::move(e));
  write_pvd();
  for (const Entry& d : dropped) {
    if (d.index >= 0) {
      std::error_code ec;
      std::filesystem::remove(run_dir_ / d.file, ec);
    }
  }
}

void FrameWriter::write_pvd() const {
  write_file_atomically(pvd_path(), [&](std::ostream& os) {
    std::string s;
    s += "<?xml version=\"1.0\"?>\n";
    s += fmt::format("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"{}\">\n",
                     kByteOrder);
    s += "  <Collection>\n";
    for (const Entry& e : entries_) {
      s += "    <DataSet timestep=\"";
      csv::append_double(s, e.time);
      s += fmt::format("\" group=\"\" part=\"0\" file=\"{}\"/>\n", e.file);
    }
    s += "  </Collection>\n</VTKFile>\n";
    os << s;
  });
}

}  // namespace sedpack
